#pragma once
/// The operator window's settings file (issue 8): what it holds, how it is read and written.
/// The file is outside input (a user may edit it, a disk may garble it), so every value is
/// checked: one that is missing takes its default silently; one that cannot be parsed or is
/// out of range takes its DEFAULT (never the nearest extreme: links=1e9 is a typo, not a wish
/// for 1000 links), and a message names the key and quotes the value (ctr::quoteExcerpt).
///
/// Qt Core only (no widgets), so that the libFuzzer target can drive readGuiSettings.
///
/// | key                        | value                                   | default           |
/// |----------------------------|-----------------------------------------|-------------------|
/// | estimator/scheme           | paper, midpoint, midpoint2              | midpoint2         |
/// | estimator/links            | whole number, 1..1000                   | 50                |
/// | estimator/gravity          | true, false (or 1, 0)                   | true              |
/// | estimator/model            | algorithm1, cosserat, both              | algorithm1        |
/// | estimator/filterOn         | true, false                             | true              |
/// | estimator/filterOrder      | whole number, 1..8                      | 5                 |
/// | estimator/filterCutoffHz   | number, 0.1..4000 (Hz)                  | 30                |
/// | robot/path                 | a robot file                            | (the bundled one) |
/// | theme/dark                 | true, false                             | false             |
/// | overlay/cosserat,          | true, false                             | (the view's)      |
/// | /comparison, /truth,       |                                         |                   |
/// | /markers, /tip             |                                         |                   |
/// | window/geometry, /state    | what QMainWindow saved                  | (none)            |

#include <QByteArray>
#include <QMap>
#include <QString>
#include <QStringList>

#include "common/estimator_settings.h"

class QSettings;

namespace ctr::gui {

/// Everything the settings file holds, as one value.
struct GuiSettings {
    ui::EstimatorSettings estimator;  ///< defaults: ui::EstimatorSettings{} (scheme midpoint2)
    QString robotPath;                ///< empty: the bundled example robot
    bool darkTheme = false;
    QByteArray geometry;              ///< QWidget::saveGeometry(); empty: none saved
    QByteArray state;                 ///< QMainWindow::saveState(); empty: none saved
    /// The View menu's overlay switches the file sets, by key ("overlay/truth"); keys the file
    /// does not set (or sets to something unparsable) are absent: the view's default holds.
    QMap<QString, bool> overlays;
};

/// The overlay keys the window saves (kOverlayKeys[i] for its View menu's i-th overlay).
inline constexpr const char* kOverlayKeys[] = {"overlay/cosserat", "overlay/comparison", "overlay/truth",
                                               "overlay/markers", "overlay/tip"};

/// What readGuiSettings found: the settings, and one message per value it replaced by its
/// default ("settings: estimator/links: '1e9' is not a whole number in 1..1000; using the
/// default 50"), in the order of the table above.
struct GuiSettingsRead {
    GuiSettings settings;
    QStringList messages;
};

/// Reads every key of the table from `file` (values as QSettings gives them: text from an INI
/// file, typed values from this process's own writes). Pure: reads `file` only, writes
/// nothing. Never throws (except std::bad_alloc).
GuiSettingsRead readGuiSettings(QSettings& file);

/// Writes every key of the table (the overlays in s.overlays only). Does not sync.
void writeGuiSettings(QSettings& file, const GuiSettings& s);

/// ctr::quoteExcerpt for Qt text (its UTF-8 bytes): "'abc'", control bytes escaped, at most
/// 40 bytes shown. For messages that quote outside text (settings values, arguments).
QString quoteExcerpt(const QString& text);

/// The user's settings file: <config>/ctrsense/ctrsense.conf (INI; on Linux
/// $XDG_CONFIG_HOME, else ~/.config), where QSettings() keeps this organisation's and
/// application's settings. Needs the application's organisation and name set.
QString userSettingsPath();

/// Empty when `path` may be used as the settings file: it does not exist yet (it is created
/// when saving), or it is a regular file of at most ctr::kMaxDescriptionBytes (16 MiB,
/// ctr::checkInputFile). Otherwise "<path>: <reason>" ("is a FIFO (named pipe), not a regular
/// file"): a FIFO would block the GUI thread on its first read, /dev/zero never end.
QString settingsFileProblem(const QString& path);

}  // namespace ctr::gui
