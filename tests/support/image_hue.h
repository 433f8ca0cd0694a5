#pragma once
// Pixel counts by colour for the tests that look at rendered images (header-only, Qt Gui).

#include <QColor>
#include <QImage>

#include <algorithm>
#include <cstdlib>

namespace ctr::test {

/// The pixels of `img` whose hue is within 12 degrees of `c`'s, among those saturated (HSL
/// saturation >= 80 of 255) and not dark (lightness >= 40): shading changes the lightness of a
/// lit tube, not its hue. Fully transparent pixels do not count.
inline int countHue(const QImage& img, const QColor& c) {
    int n = 0;
    const int hue = c.hslHue();
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x) {
            const QColor p = img.pixelColor(x, y);
            if (p.alpha() == 0 || p.hslSaturation() < 80 || p.lightness() < 40) continue;
            const int d = std::abs(p.hslHue() - hue);
            if (std::min(d, 360 - d) < 12) ++n;
        }
    return n;
}

}  // namespace ctr::test
