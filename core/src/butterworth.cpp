#include "ctr/butterworth.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace ctr {

namespace {

// Local constant: the library promises C++17 to its users (std::numbers is C++20).
constexpr double kPi = 3.141592653589793238462643383279502884;
constexpr int kMaxOrder = 8;

/// A double for an error message: the shortest of %.15g / %.17g that reads back exactly, so a
/// cutoff a hair above fs/2 is not printed as "500" next to "must be below 500".
std::string formatValue(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.15g", v);
    if (std::isfinite(v) && std::strtod(buf, nullptr) != v)
        std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

}  // namespace

ButterworthDesign::ButterworthDesign(int order, double cutoffHz, double sampleRateHz)
    : m_order(order), m_cutoffHz(cutoffHz), m_sampleRateHz(sampleRateHz) {
    if (order < 1 || order > kMaxOrder)
        throw std::invalid_argument("Butterworth order must be in 1.." + std::to_string(kMaxOrder) +
                                    ", got " + std::to_string(order));
    if (!std::isfinite(sampleRateHz) || sampleRateHz <= 0)
        throw std::invalid_argument("Butterworth sample rate must be finite and > 0 Hz, got " +
                                    formatValue(sampleRateHz));
    if (!std::isfinite(cutoffHz) || cutoffHz <= 0 || cutoffHz >= sampleRateHz / 2)
        throw std::invalid_argument("Butterworth cutoff must be finite and in (0, " +
                                    formatValue(sampleRateHz / 2) +
                                    ") Hz (half the sample rate), got " + formatValue(cutoffHz));

    // Step 2, pre-warping: Wc = 2 fs tan(pi fc / fs). Working with s / (2 fs) the factor 2 fs
    // cancels in the bilinear map z = (1 + s / (2 fs)) / (1 - s / (2 fs)), leaving
    // Wn = Wc / (2 fs) = tan(pi fc / fs) as the only frequency parameter.
    const double wn = std::tan(kPi * cutoffHz / sampleRateHz);
    const double wn2 = wn * wn;

    // Step 1, analog prototype: s_k = Wc exp(j theta_k), theta_k = pi (2k + N - 1) / (2N),
    // k = 1..N, all in the left half plane. s_k and s_{N+1-k} are conjugates, so k = 1..N/2
    // gives one pole of each pair; for odd N, k = (N + 1) / 2 is the real pole s = -Wc.
    // The pairs are emitted from the lowest Q (k = N/2, farthest from the j axis) to the
    // highest (k = 1), as scipy's zpk2sos orders them: the sharpest resonance comes last, so
    // no intermediate signal carries its peaking. The first-order section goes last (header).
    m_sections.reserve(static_cast<std::size_t>((order + 1) / 2));
    for (int k = order / 2; k >= 1; --k) {
        const double theta = kPi * (2.0 * k + order - 1) / (2.0 * order);
        const double u = wn * std::cos(theta);  // Re(s_k) / (2 fs) < 0
        // Step 3, bilinear transform of the pair: z_k = (1 + s) / (1 - s) with s = Wn e^{j theta}
        // gives denominator 1 - 2 Re(z_k) z^-1 + |z_k|^2 z^-2 with, over d = |1 - s|^2,
        // Re(z_k) = (1 - Wn^2) / d and |z_k|^2 = |1 + s|^2 / d. The two zeros at s = infinity
        // map to z = -1: numerator g (1 + z^-1)^2.
        const double d = 1.0 - 2.0 * u + wn2;
        Biquad s;
        s.a1 = -2.0 * (1.0 - wn2) / d;
        s.a2 = (1.0 + 2.0 * u + wn2) / d;
        // Step 4, unit DC gain: H(1) = 4 g / (1 + a1 + a2) = 1. The sum is taken from the stored
        // coefficients, so the rounded section has DC gain 1 to the last bit; for poles near
        // z = 1 (a1 ~ -2, a2 ~ 1) both additions are exact by Sterbenz's lemma.
        const double dc = (1.0 + s.a1) + s.a2;
        if (!(dc > 0))  // poles rounded onto z = 1: fc / fs below ~1e-8
            throw std::invalid_argument("Butterworth cutoff " + formatValue(cutoffHz) +
                                        " Hz is too small for double precision at a sample rate "
                                        "of " +
                                        formatValue(sampleRateHz) + " Hz");
        s.b0 = dc / 4;
        s.b1 = 2 * s.b0;
        s.b2 = s.b0;
        m_sections.push_back(s);
    }
    if (order % 2 == 1) {
        // Real pole s = -Wc: z = (1 - Wn) / (1 + Wn), zero at z = -1, unit DC gain (steps 3, 4).
        Biquad s;
        s.a1 = -(1.0 - wn) / (1.0 + wn);
        const double dc = 1.0 + s.a1;
        if (!(dc > 0))
            throw std::invalid_argument("Butterworth cutoff " + formatValue(cutoffHz) +
                                        " Hz is too small for double precision at a sample rate "
                                        "of " +
                                        formatValue(sampleRateHz) + " Hz");
        s.b0 = dc / 2;
        s.b1 = s.b0;
        m_sections.push_back(s);
    }
}

std::complex<double> ButterworthDesign::response(double frequencyHz) const {
    const std::complex<double> zi = std::polar(1.0, -2.0 * kPi * frequencyHz / m_sampleRateHz);
    const std::complex<double> zi2 = zi * zi;
    std::complex<double> h = 1.0;
    for (const Biquad& s : m_sections)
        h *= (s.b0 + s.b1 * zi + s.b2 * zi2) / (1.0 + s.a1 * zi + s.a2 * zi2);
    return h;
}

std::vector<std::complex<double>> ButterworthDesign::poles() const {
    // Roots of z^2 + a1 z + a2 from the stored coefficients: the poles the filter realises.
    std::vector<std::complex<double>> p;
    p.reserve(static_cast<std::size_t>(m_order));
    for (const Biquad& s : m_sections) {
        if (s.a2 == 0) {  // first-order section
            p.emplace_back(-s.a1, 0.0);
            continue;
        }
        const double re = -s.a1 / 2;
        const double disc = re * re - s.a2;
        if (disc < 0) {
            p.emplace_back(re, std::sqrt(-disc));
            p.emplace_back(re, -std::sqrt(-disc));
        } else {  // not reached for Butterworth pairs, kept so poles() is right for any biquad
            const double r = re + std::copysign(std::sqrt(disc), re);  // no cancellation
            p.emplace_back(r, 0.0);
            p.emplace_back(r != 0 ? s.a2 / r : 0.0, 0.0);
        }
    }
    return p;
}

template <int K>
ButterworthFilter<K>::ButterworthFilter(const ButterworthDesign& design) {
    const std::vector<Biquad>& sections = design.sections();
    // Cannot happen for a validated design (order <= 8); guards the fixed array.
    if (sections.size() > static_cast<std::size_t>(kMaxSections))
        throw std::invalid_argument("ButterworthFilter holds at most " +
                                    std::to_string(kMaxSections) + " sections, design has " +
                                    std::to_string(sections.size()));
    std::copy(sections.begin(), sections.end(), m_sec.begin());
    m_count = static_cast<int>(sections.size());
    for (int i = 0; i < kMaxSections; ++i) {
        m_z1[i].setZero();
        m_z2[i].setZero();
    }
}

template <int K>
typename ButterworthFilter<K>::Sample ButterworthFilter<K>::process(const Sample& x) noexcept {
    if (!m_primed) {
        // Steady state for a constant input x: every section has unit DC gain (design step 4),
        // so each one's input and output both equal x. Transposed direct form II
        //   y = b0 v + z1,  z1' = b1 v - a1 y + z2,  z2' = b2 v - a2 y
        // with v = y = x and z' = z gives z1 = (1 - b0) x and z2 = (b2 - a2) x.
        for (int i = 0; i < m_count; ++i) {
            m_z1[i] = (1.0 - m_sec[i].b0) * x;
            m_z2[i] = (m_sec[i].b2 - m_sec[i].a2) * x;
        }
        m_primed = true;
    }
    Sample v = x;
    for (int i = 0; i < m_count; ++i) {
        const Biquad& s = m_sec[i];
        const Sample y = s.b0 * v + m_z1[i];
        m_z1[i] = s.b1 * v - s.a1 * y + m_z2[i];
        m_z2[i] = s.b2 * v - s.a2 * y;
        v = y;
    }
    return v;
}

template class ButterworthFilter<1>;
template class ButterworthFilter<6>;

std::size_t ButterworthDesign::settlingSamples(double tolerance) const {
    if (!(tolerance > 0 && tolerance < 1))
        throw std::invalid_argument("settlingSamples: tolerance must be in (0, 1)");
    double slowest = 0;
    for (const std::complex<double>& p : poles()) slowest = std::max(slowest, std::abs(p));
    // |p|^n < tolerance from n = log(tolerance) / log|p| on; 4x that covers the residues'
    // factor (the error is then below tolerance^4 times it).
    const double envelope = std::ceil(std::log(tolerance) / std::log(slowest));
    const auto horizon = static_cast<std::size_t>(4 * envelope) + 16;
    ButterworthFilter<1> f(*this);
    (void)f.process(ButterworthFilter<1>::Sample::Zero());  // primed at 0
    std::size_t last = 0;
    for (std::size_t n = 1; n <= horizon; ++n)
        if (std::abs(f.process(ButterworthFilter<1>::Sample::Ones())(0) - 1.0) > tolerance) last = n;
    return last + 1;
}

std::vector<double> filtfilt(const ButterworthDesign& design, const std::vector<double>& x) {
    const std::size_t n = x.size();
    if (n < 2) return x;  // nothing to filter: empty, or a single value (a constant record)
    // Padding as scipy's sosfiltfilt: 3 (2 sections + 1) samples, at most n - 1 so that the odd
    // extension only reflects samples inside the record.
    const std::size_t pad = std::min<std::size_t>(3 * (2 * design.sections().size() + 1), n - 1);
    // Odd extension about each end point (2 x0 - x[i]): continues value and slope, so the
    // primed filter meets no step at the record's edges.
    std::vector<double> e(n + 2 * pad);
    for (std::size_t i = 1; i <= pad; ++i) {
        e[pad - i] = 2 * x[0] - x[i];
        e[pad + n - 1 + i] = 2 * x[n - 1] - x[n - 1 - i];
    }
    std::copy(x.begin(), x.end(), e.begin() + static_cast<std::ptrdiff_t>(pad));

    // Each pass starts in the steady state of its first value, as lfilter_zi * x[0] does in
    // scipy: ButterworthFilter primes exactly that way on its first sample.
    using Filter = ButterworthFilter<1>;
    Filter f(design);
    for (double& v : e) v = f.process(Filter::Sample::Constant(v))(0);
    f.reset();
    for (auto it = e.rbegin(); it != e.rend(); ++it)
        *it = f.process(Filter::Sample::Constant(*it))(0);

    return std::vector<double>(e.begin() + static_cast<std::ptrdiff_t>(pad),
                               e.begin() + static_cast<std::ptrdiff_t>(pad + n));
}

}  // namespace ctr
