// Tests of ctr/butterworth.h: the design against Butterworth's closed-form properties, the
// causal filter against the design's own response (an independent route: time domain vs
// frequency domain), the 6-channel filter against six 1-channel ones, and filtfilt.
#include <QtTest>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "ctr/butterworth.h"

using ctr::ButterworthDesign;
using ctr::ButterworthFilter;
using Cplx = std::complex<double>;

namespace {

constexpr double kPi = 3.141592653589793238462643383279502884;

/// Rows for every order 1..8 at three (cutoff, sample rate) pairs: a 1 kHz F/T sensor with a
/// 30 Hz cutoff, the paper's 333 Hz estimation rate with 5 Hz (fc / fs = 0.015, the poles
/// closest to z = 1, the hardest case numerically) and a fast 8 kHz stream with 100 Hz.
void addDesignRows() {
    QTest::addColumn<int>("order");
    QTest::addColumn<double>("cutoffHz");
    QTest::addColumn<double>("sampleRateHz");
    const double pairs[][2] = {{30, 1000}, {5, 333}, {100, 8000}};
    for (int order = 1; order <= 8; ++order)
        for (const auto& p : pairs)
            QTest::addRow("N=%d fc=%g fs=%g", order, p[0], p[1]) << order << p[0] << p[1];
}

/// Bound on the impulse response: the poles are distinct, so h[n] = sum_k c_k p_k^n for n >= 1
/// (plus a direct term at n = 0) and |h[n]| <= C r^n with C = sum |c_k|, r = max |p_k|. With
/// H(z) = g (1 + z^-1)^N / prod_j (1 - p_j z^-1), g the product of the sections' b0, the
/// residues are c_k = g (1 + 1/p_k)^N / prod_{j != k} (1 - p_j / p_k).
struct Envelope {
    double c = 0, r = 0;

    explicit Envelope(const ButterworthDesign& d) {
        const std::vector<Cplx> p = d.poles();
        double g = 1;
        for (const ctr::Biquad& s : d.sections()) g *= s.b0;
        for (std::size_t k = 0; k < p.size(); ++k) {
            Cplx ck = g * std::pow(1.0 + 1.0 / p[k], d.order());
            for (std::size_t j = 0; j < p.size(); ++j)
                if (j != k) ck /= 1.0 - p[j] / p[k];
            c += std::abs(ck);
            r = std::max(r, std::abs(p[k]));
        }
    }
    /// Samples after which C r^n <= level.
    int samplesBelow(double level) const {
        return std::max(1, static_cast<int>(std::ceil(std::log(level / c) / std::log(r))));
    }
};

double step(ButterworthFilter<1>& f, double x) {
    return f.process(ButterworthFilter<1>::Sample::Constant(x))(0);
}

/// Least-squares fit y[n] = A sin(w n + phi) + B cos(w n + phi) over [begin, end); returns the
/// complex gain A + jB relative to the reference sin(w n + phi). Exact for a pure sinusoid of
/// that frequency, whatever the window (no need for whole periods).
Cplx fitGain(const std::vector<double>& y, double w, double phi, int begin, int end) {
    double ss = 0, cc = 0, sc = 0, ys = 0, yc = 0;
    for (int n = begin; n < end; ++n) {
        const double s = std::sin(w * n + phi), c = std::cos(w * n + phi);
        ss += s * s;
        cc += c * c;
        sc += s * c;
        ys += y[static_cast<std::size_t>(n)] * s;
        yc += y[static_cast<std::size_t>(n)] * c;
    }
    const double det = ss * cc - sc * sc;
    return {(ys * cc - yc * sc) / det, (yc * ss - ys * sc) / det};
}

std::vector<double> sine(int n, double w, double phi) {
    std::vector<double> x(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) x[static_cast<std::size_t>(i)] = std::sin(w * i + phi);
    return x;
}

}  // namespace

class TestButterworth : public QObject {
    Q_OBJECT

private slots:
    void sections_data() { addDesignRows(); }
    void sections();
    void dcGain_data() { addDesignRows(); }
    void dcGain();
    void cutoffGain_data() { addDesignRows(); }
    void cutoffGain();
    void rollOff_data();
    void rollOff();
    void monotonic_data() { addDesignRows(); }
    void monotonic();
    void stability_data() { addDesignRows(); }
    void stability();
    void sineMatchesResponse_data() { addDesignRows(); }
    void sineMatchesResponse();
    void sixChannelsMatchOne_data() { addDesignRows(); }
    void sixChannelsMatchOne();
    void constantPassesFromFirstSample_data() { addDesignRows(); }
    void constantPassesFromFirstSample();
    void reset_data() { addDesignRows(); }
    void reset();
    void filtfiltZeroPhase_data() { addDesignRows(); }
    void filtfiltZeroPhase();
    void filtfiltStopBand_data() { addDesignRows(); }
    void filtfiltStopBand();
    void filtfiltConstant_data() { addDesignRows(); }
    void filtfiltConstant();
    void matchesScipy();
    void settlingSamples_data() { addDesignRows(); }
    void settlingSamples();
    void invalidArguments_data();
    void invalidArguments();
};

void TestButterworth::sections() {
    QFETCH(int, order);
    QFETCH(double, cutoffHz);
    QFETCH(double, sampleRateHz);
    const ButterworthDesign d(order, cutoffHz, sampleRateHz);
    QCOMPARE(d.order(), order);
    QCOMPARE(d.cutoffHz(), cutoffHz);
    QCOMPARE(d.sampleRateHz(), sampleRateHz);

    // ceil(N / 2) sections, the first-order one (b2 = a2 = 0) last for odd N.
    const std::vector<ctr::Biquad>& s = d.sections();
    QCOMPARE(static_cast<int>(s.size()), (order + 1) / 2);
    for (std::size_t i = 0; i < s.size(); ++i) {
        const bool firstOrder = order % 2 == 1 && i + 1 == s.size();
        QCOMPARE(s[i].b2 == 0 && s[i].a2 == 0, firstOrder);
        // Zeros at z = -1: the numerator vanishes at z^-1 = -1. Exact, since b1 = 2 b0 and
        // b2 = b0 (or b1 = b0) are stored as exact multiples.
        QCOMPARE(s[i].b0 - s[i].b1 + s[i].b2, 0.0);
    }

    // poles() (roots of the stored sections) against the bilinear map of the analog prototype,
    // z = (2 fs + s) / (2 fs - s) with s = Wc exp(j pi (2k + N - 1) / (2N)). Tolerance 1e-10:
    // coefficient rounding (~1e-16) is amplified by 1 / |p - conj(p)|, at most ~30 here (the
    // closest pair, N = 8 at 5 Hz / 333 Hz, is 0.036 apart), so the poles agree to ~1e-14;
    // 1e-10 is loose yet still far below any pole spacing.
    const double wc = 2 * sampleRateHz * std::tan(kPi * cutoffHz / sampleRateHz);
    std::vector<Cplx> expected;
    for (int k = 1; k <= order; ++k) {
        const Cplx sk = wc * std::polar(1.0, kPi * (2.0 * k + order - 1) / (2.0 * order));
        expected.push_back((2 * sampleRateHz + sk) / (2 * sampleRateHz - sk));
    }
    const std::vector<Cplx> p = d.poles();
    QCOMPARE(static_cast<int>(p.size()), order);
    for (const Cplx& e : expected) {
        double nearest = std::numeric_limits<double>::infinity();
        for (const Cplx& q : p) nearest = std::min(nearest, std::abs(q - e));
        QVERIFY2(nearest < 1e-10, qPrintable(QString("pole %1%2j: nearest computed pole %3 away")
                                                 .arg(e.real())
                                                 .arg(e.imag(), 0, 'g', 6, '+')
                                                 .arg(nearest)));
    }
}

void TestButterworth::dcGain() {
    QFETCH(int, order);
    QFETCH(double, cutoffHz);
    QFETCH(double, sampleRateHz);
    const ButterworthDesign d(order, cutoffHz, sampleRateHz);
    // Each section is normalised to unit DC gain from its own stored coefficients, so the
    // cascade's gain is 1 up to a few roundings in evaluating the ratio: 1e-12 is ample.
    const Cplx h0 = d.response(0);
    QVERIFY2(std::abs(std::abs(h0) - 1) < 1e-12,
             qPrintable(QString::number(std::abs(h0), 'g', 17)));
    QVERIFY(std::abs(h0.imag()) < 1e-12);  // and zero phase at DC
}

void TestButterworth::cutoffGain() {
    QFETCH(int, order);
    QFETCH(double, cutoffHz);
    QFETCH(double, sampleRateHz);
    const ButterworthDesign d(order, cutoffHz, sampleRateHz);
    // Pre-warping makes the digital response at fc equal the analog one at Wc exactly, where a
    // Butterworth filter has |H| = 1/sqrt(2) and phase -N pi / 4. Evaluation rounding is
    // ~1e-16 / |1 - p|^2 ~ 1e-13 for the poles nearest z = 1 here; 1e-9 leaves a wide margin.
    const Cplx hc = d.response(cutoffHz);
    QVERIFY2(std::abs(std::abs(hc) - 1 / std::sqrt(2.0)) < 1e-9,
             qPrintable(QString::number(std::abs(hc), 'g', 17)));
    QVERIFY(std::abs(hc / std::abs(hc) - std::polar(1.0, -order * kPi / 4)) < 1e-9);
}

void TestButterworth::rollOff_data() {
    QTest::addColumn<int>("order");
    for (int order = 1; order <= 8; ++order) QTest::addRow("N=%d", order) << order;
}

void TestButterworth::rollOff() {
    QFETCH(int, order);
    // fc = 10 Hz at fs = 100 kHz: tan(pi f / fs) = pi f / fs within 3e-4 up to 100 fc, so
    // frequency warping (and the zeros at Nyquist) do not bend the asymptote. Between 10 fc and
    // 100 fc the analog Butterworth falls by 10 log10((1 + 100^2N) / (1 + 10^2N)) dB, which is
    // 20 N - 0.04 dB for N = 1 and closer for higher orders: 0.5 dB covers both effects.
    const ButterworthDesign d(order, 10, 1e5);
    const double dropDb = 20 * std::log10(std::abs(d.response(100)) / std::abs(d.response(1000)));
    QVERIFY2(std::abs(dropDb - 20.0 * order) < 0.5, qPrintable(QString::number(dropDb)));
}

void TestButterworth::monotonic() {
    QFETCH(int, order);
    QFETCH(double, cutoffHz);
    QFETCH(double, sampleRateHz);
    const ButterworthDesign d(order, cutoffHz, sampleRateHz);
    // Butterworth is maximally flat with no ripple: |H| never rises on 0..fs/2 and never exceeds
    // 1. Slack 1e-12: near DC |H| changes by less than evaluation rounding (~1e-13, see
    // cutoffGain), which must not count as a rise.
    constexpr int kPoints = 4000;
    double previous = std::abs(d.response(0));
    for (int i = 1; i <= kPoints; ++i) {
        const double f = 0.5 * sampleRateHz * i / kPoints;
        const double m = std::abs(d.response(f));
        QVERIFY2(m <= previous + 1e-12, qPrintable(QString("|H| rises at %1 Hz").arg(f)));
        QVERIFY(m <= 1 + 1e-12);
        previous = m;
    }
    // The N zeros at z = -1 make Nyquist a null (|H| ~ 1e-16^N from rounding e^{j pi}).
    QVERIFY(previous < 1e-12);
}

void TestButterworth::stability() {
    QFETCH(int, order);
    QFETCH(double, cutoffHz);
    QFETCH(double, sampleRateHz);
    const ButterworthDesign d(order, cutoffHz, sampleRateHz);
    for (const Cplx& p : d.poles())
        QVERIFY2(std::abs(p) < 1, qPrintable(QString::number(std::abs(p), 'g', 17)));

    // The envelope bound C r^n (see Envelope) reaches 1e-10 after nb samples; the measured
    // impulse response must then stay below 1e-9 (one decade for rounding, whose floor is
    // ~1e-16). r < 1 makes nb finite: stability shown in the time domain too.
    const Envelope env(d);
    const int nb = env.samplesBelow(1e-10);
    QVERIFY2(nb < 100000, qPrintable(QString::number(nb)));
    ButterworthFilter<1> f(d);
    step(f, 0);  // primes the state to zero, so the next samples give the impulse response
    double sum = 0, tail = 0;
    for (int n = 0; n <= 2 * nb; ++n) {
        const double h = step(f, n == 0 ? 1.0 : 0.0);
        sum += h;
        if (n >= nb) tail = std::max(tail, std::abs(h));
    }
    QVERIFY2(tail < 1e-9, qPrintable(QString("|h[n]| = %1 after n = %2").arg(tail).arg(nb)));
    // sum h[n] = H(1) = 1: it really was the impulse response. The tail beyond 2 nb is below
    // C r^(2 nb) / (1 - r) < 1e-18, and summing rounds by ~nb * 1e-16: 1e-9 covers both.
    QVERIFY2(std::abs(sum - 1) < 1e-9, qPrintable(QString::number(sum, 'g', 17)));
}

void TestButterworth::sineMatchesResponse() {
    QFETCH(int, order);
    QFETCH(double, cutoffHz);
    QFETCH(double, sampleRateHz);
    const ButterworthDesign d(order, cutoffHz, sampleRateHz);
    const Envelope env(d);
    for (const double ratio : {0.1, 0.5, 1.0, 2.0, 4.0}) {
        const double fHz = ratio * cutoffHz;
        const double w = 2 * kPi * fHz / sampleRateHz;
        const Cplx h = d.response(fHz);
        // Skip the start-up transient (its size is of order the input's) until the envelope is
        // 1e-7 |H|, then fit over at least 20 periods. The fit of a pure sinusoid is exact, so
        // the only errors are that residue and rounding: 1e-3 relative is very safe.
        const int settle = env.samplesBelow(1e-7 * std::abs(h));
        const int window = std::max(4000, static_cast<int>(20 * 2 * kPi / w));
        const double phi = 0.3;  // so that the first sample (which primes the state) is not 0
        const std::vector<double> x = sine(settle + window, w, phi);
        ButterworthFilter<1> f(d);
        std::vector<double> y(x.size());
        for (std::size_t n = 0; n < x.size(); ++n) y[n] = step(f, x[n]);
        // The complex gain checks amplitude and phase (the phase lag) in one comparison.
        const Cplx g = fitGain(y, w, phi, settle, settle + window);
        QVERIFY2(std::abs(g - h) < 1e-3 * std::abs(h),
                 qPrintable(QString("f = %1 Hz: measured |G| = %2 arg %3, |H| = %4 arg %5")
                                .arg(fHz)
                                .arg(std::abs(g), 0, 'g', 10)
                                .arg(std::arg(g))
                                .arg(std::abs(h), 0, 'g', 10)
                                .arg(std::arg(h))));
    }
}

void TestButterworth::sixChannelsMatchOne() {
    QFETCH(int, order);
    QFETCH(double, cutoffHz);
    QFETCH(double, sampleRateHz);
    const ButterworthDesign d(order, cutoffHz, sampleRateHz);
    // Wrench-like channels: forces with offsets of a few N and noise, small moments.
    const double offset[6] = {2.0, -3.5, 9.81, 0.01, -0.02, 0.005};
    const double amp[6] = {0.5, 1.0, 0.2, 0.003, 0.001, 0.0004};
    std::mt19937 rng(12345);
    std::uniform_real_distribution<double> noise(-1, 1);
    ctr::WrenchFilter f6(d);
    std::vector<ButterworthFilter<1>> f1(6, ButterworthFilter<1>(d));
    for (int n = 0; n < 3000; ++n) {
        ctr::Vec6 x;
        for (int c = 0; c < 6; ++c) x(c) = offset[c] + amp[c] * noise(rng);
        const ctr::Vec6 y = f6.process(x);
        for (int c = 0; c < 6; ++c) {
            const double y1 = step(f1[static_cast<std::size_t>(c)], x(c));
            // Same operations in the same order per lane; vectorisation does not change IEEE
            // results, so expect equality. 1e-15 of the channel's scale allows for a compiler
            // contracting a * b + c into one FMA in only one of the two code paths.
            QVERIFY2(std::abs(y(c) - y1) <= 1e-15 * (std::abs(offset[c]) + amp[c]),
                     qPrintable(QString("sample %1 channel %2: %3 vs %4")
                                    .arg(n)
                                    .arg(c)
                                    .arg(y(c), 0, 'g', 17)
                                    .arg(y1, 0, 'g', 17)));
        }
    }
}

void TestButterworth::constantPassesFromFirstSample() {
    QFETCH(int, order);
    QFETCH(double, cutoffHz);
    QFETCH(double, sampleRateHz);
    const ButterworthDesign d(order, cutoffHz, sampleRateHz);
    const int n = Envelope(d).samplesBelow(1e-10);  // long enough for any transient to show
    // Priming puts every section in its steady state, so there is no transient at all: the
    // error is rounding only (a few ulp per section, not amplified by a stable cascade), 1e-12
    // relative is ample.
    for (const double c : {1.0, -1234.5, 1e-3}) {
        ButterworthFilter<1> f(d);
        for (int i = 0; i < n; ++i) {
            const double y = step(f, c);
            QVERIFY2(std::abs(y - c) <= 1e-12 * std::abs(c),
                     qPrintable(QString("sample %1: %2").arg(i).arg(y, 0, 'g', 17)));
        }
    }
    ctr::Vec6 w;
    w << 2.0, -3.5, 9.81, 0.01, -0.02, 0.005;
    ctr::WrenchFilter f6(d);
    for (int i = 0; i < n; ++i)
        QVERIFY((f6.process(w) - w).cwiseAbs().maxCoeff() <= 1e-12 * w.cwiseAbs().maxCoeff());
}

void TestButterworth::reset() {
    QFETCH(int, order);
    QFETCH(double, cutoffHz);
    QFETCH(double, sampleRateHz);
    const ButterworthDesign d(order, cutoffHz, sampleRateHz);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> noise(-5, 5);
    std::vector<double> s(500);
    for (double& v : s) v = noise(rng);

    ButterworthFilter<1> f(d), fresh(d);
    for (int i = 0; i < 200; ++i) step(f, noise(rng));  // some unrelated history
    f.reset();
    // After reset() the first sample primes again: a constant comes out unchanged at once
    // (tolerance as in constantPassesFromFirstSample).
    for (int i = 0; i < 100; ++i) QVERIFY(std::abs(step(f, 42.0) - 42.0) <= 1e-12 * 42.0);
    f.reset();
    // And nothing of the old state survives: the same arithmetic on the same inputs as a
    // fresh filter, so the outputs are bitwise equal.
    for (const double v : s) QCOMPARE(step(f, v), step(fresh, v));
}

void TestButterworth::filtfiltZeroPhase() {
    QFETCH(int, order);
    QFETCH(double, cutoffHz);
    QFETCH(double, sampleRateHz);
    const ButterworthDesign d(order, cutoffHz, sampleRateHz);
    const double fHz = 0.2 * cutoffHz;  // well inside the pass band
    const double w = 2 * kPi * fHz / sampleRateHz;
    const double h2 = std::norm(d.response(fHz));  // |H|^2, the gain of the two passes
    // Each pass starts with a transient of the order of the signal (the padding is short
    // against the filter's memory); outside `edge` samples from either end its envelope is
    // below 1e-11, so in the middle y = |H|^2 x to ~1e-10: tolerance 1e-8.
    const int edge = Envelope(d).samplesBelow(1e-11);
    const int window = std::max(4000, static_cast<int>(20 * 2 * kPi / w));
    const int n = 2 * edge + window;
    const double phi = 0.3;
    const std::vector<double> x = sine(n, w, phi);
    const std::vector<double> y = ctr::filtfilt(d, x);
    QCOMPARE(y.size(), x.size());
    for (int i = edge; i < edge + window; ++i) {
        const std::size_t k = static_cast<std::size_t>(i);
        QVERIFY2(std::abs(y[k] - h2 * x[k]) < 1e-8,
                 qPrintable(QString("sample %1: %2 vs %3").arg(i).arg(y[k]).arg(h2 * x[k])));
        // Against the input itself: no lag, only the small pass-band attenuation 1 - |H|^2.
        QVERIFY(std::abs(y[k] - x[k]) <= (1 - h2) + 1e-8);
    }
    // The fitted gain is real (zero phase) and equals |H|^2 (same 1e-8 as above) ...
    const Cplx g = fitGain(y, w, phi, edge, edge + window);
    QVERIFY2(std::abs(g - h2) < 1e-8,
             qPrintable(QString("%1 %2j vs %3").arg(g.real()).arg(g.imag()).arg(h2)));
    // ... whereas the causal filter lags by arg H (0.2 rad for N = 1 up to 1.0 rad for N = 8
    // here), so the zero-phase check above does discriminate.
    ButterworthFilter<1> f(d);
    std::vector<double> yc(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) yc[i] = step(f, x[i]);
    QVERIFY(std::arg(fitGain(yc, w, phi, edge, edge + window)) < -0.1);
}

void TestButterworth::filtfiltStopBand() {
    QFETCH(int, order);
    QFETCH(double, cutoffHz);
    QFETCH(double, sampleRateHz);
    const ButterworthDesign d(order, cutoffHz, sampleRateHz);
    const double fHz = 3 * cutoffHz;  // in the stop band, below fs/2 for every row
    QVERIFY(fHz < 0.45 * sampleRateHz);
    const double w = 2 * kPi * fHz / sampleRateHz;
    const double h2 = std::norm(d.response(fHz));  // 0.1 for N = 1 down to 2e-8 for N = 8
    // The edge transients (of the order of the signal) must fall to 1e-6 |H|^2 before the
    // fitted window, so that they shift the fitted gain by far less than the 1e-3 relative
    // asserted; rounding noise (~1e-16, averaged by the fit) is smaller still.
    const int edge = Envelope(d).samplesBelow(1e-6 * h2);
    const int window = std::max(4000, static_cast<int>(20 * 2 * kPi / w));
    const double phi = 0.3;
    const std::vector<double> x = sine(2 * edge + window, w, phi);
    const std::vector<double> y = ctr::filtfilt(d, x);
    const Cplx g = fitGain(y, w, phi, edge, edge + window);
    QVERIFY2(std::abs(g - h2) < 1e-3 * h2, qPrintable(QString("gain %1 %2j vs |H|^2 = %3")
                                                          .arg(g.real(), 0, 'g', 10)
                                                          .arg(g.imag(), 0, 'g', 10)
                                                          .arg(h2, 0, 'g', 10)));
}

void TestButterworth::filtfiltConstant() {
    QFETCH(int, order);
    QFETCH(double, cutoffHz);
    QFETCH(double, sampleRateHz);
    const ButterworthDesign d(order, cutoffHz, sampleRateHz);
    QVERIFY(ctr::filtfilt(d, {}).empty());
    QCOMPARE(ctr::filtfilt(d, {3.25}), std::vector<double>{3.25});
    // The odd extension of a constant is that constant and both passes start primed on it, so
    // only rounding remains (tolerance as in constantPassesFromFirstSample). Short records
    // exercise the padding clipped to size - 1.
    const double c = -7.5;
    for (const std::size_t n : {2u, 3u, 5u, 20u, 5000u}) {
        const std::vector<double> y = ctr::filtfilt(d, std::vector<double>(n, c));
        QCOMPARE(y.size(), n);
        for (const double v : y)
            QVERIFY2(std::abs(v - c) <= 1e-12 * std::abs(c),
                     qPrintable(QString("n = %1: %2").arg(n).arg(v, 0, 'g', 17)));
    }
}

void TestButterworth::matchesScipy() {
    // Third route, pinning the edges (padding, priming of both passes) that the other filtfilt
    // tests leave out: scipy 1.10.1, for n = 0..39 and x = sin(0.37 n) + 0.02 n - 0.5,
    //   sosfiltfilt(butter(4, 30, fs=1000, output='sos'), x)          (padlen 15, as ours)
    //   sosfiltfilt(butter(5, 30, fs=1000, output='sos'), x, padlen=21) (scipy's default
    //       for odd orders is 18: it does not count the first-order section's missing z^-2)
    //   sosfilt(sos, x, zi=sosfilt_zi(sos) * x[0]), sos = butter(5, 5, fs=333, output='sos')
    // Tolerance 1e-12 on values of order 1: scipy orders its sections differently and solves
    // for zi numerically (its first output is -0.5 + 4e-15), so bits differ around 1e-15.
    static const double filtfilt4[] = {
        -0.54575172026633634,  -0.52699433103002047,  -0.50575939203362563,  -0.48286006076409155,
        -0.4590610873886552,   -0.43503949838753747,  -0.41135602685179384,  -0.3884387904292671,
        -0.36657923837733614,  -0.34593896452654971,  -0.3265647978483775,   -0.30840878903435409,
        -0.2913494093765725,   -0.27521050024468297,  -0.25977521962126576,  -0.24479332264135795,
        -0.22998143008093541,  -0.21501729544740167,  -0.19953028509894163,  -0.18309116416857782,
        -0.16520470497238832,  -0.14530853599168911,  -0.12278103069490959,  -0.096959968885618447,
        -0.067172322140795312, -0.032773995582614346, 0.0068031031465029959, 0.052000510224170557,
        0.10308381628499463,   0.16009938273066179,   0.22284184170265531,   0.29083626698542192,
        0.36333767888463897,   0.43934903400787262,   0.51765722766918532,   0.59688508562531772,
        0.67555600728696552,   0.75216696688032103,   0.82526504592122985,   0.89352255584017914};
    static const double filtfilt5[] = {
        -0.40788764835505831, -0.39482448807331488,  -0.38296251232053768, -0.37220094295592421,
        -0.36247131094329843, -0.35372514039399217,  -0.3459211868532211,  -0.33901308819047937,
        -0.33293802715932952, -0.32760673237082855,  -0.32289490365309598, -0.31863597574165431,
        -0.31461505553142805, -0.31056389123139311,  -0.30615684798653908, -0.30100804921670649,
        -0.29467005901808785, -0.28663468436494932,  -0.27633662175031615, -0.2631607224482872,
        -0.24645357670538287, -0.22553990899113335,  -0.19974394151356176, -0.16841544734445887,
        -0.13095971915396445, -0.086870177093585438, -0.03576188686052971, 0.022596088713093293,
        0.088251778113687118, 0.16104711790029066,   0.24060260538734382,  0.326311525728605,
        0.4173449600058059,   0.51266812802230377,   0.61106789816268314,  0.71119056438635919,
        0.81158830327595555,  0.91077213115910949,   1.0072687205885469,   1.0996781314971906};
    static const double causal5[] = {
        -0.49999999999999589, -0.49999992321247533, -0.49999911183841317, -0.49999482915501875,
        -0.49997954162733499, -0.49993747222302681, -0.49984134341060776, -0.49965020113716796,
        -0.4993089727012478,  -0.49875009705633588, -0.49789721705495615, -0.49667058560062527,
        -0.49499355626952807, -0.49279934082828958, -0.49003714578998242, -0.48667685641645608,
        -0.48271161102677829, -0.47815787680968797, -0.47305296361355847, -0.46745024979949573,
        -0.46141269797217821, -0.45500546666303721, -0.44828854550485936, -0.44131033927573327,
        -0.43410300034488086, -0.4266800762416092,  -0.41903673052132684, -0.41115245233165959,
        -0.40299583926118204, -0.39453076376719487, -0.38572305268506019, -0.37654674634726165,
        -0.36698906708815027, -0.35705340771894872, -0.34675992437237613, -0.33614364781096129,
        -0.32525036819320574, -0.31413085421944104, -0.30283419710200893, -0.29140119184148477};
    constexpr int kN = 40;
    std::vector<double> x(kN);
    for (int i = 0; i < kN; ++i)
        x[static_cast<std::size_t>(i)] = std::sin(0.37 * i) + 0.02 * i - 0.5;

    const std::vector<double> y4 = ctr::filtfilt(ButterworthDesign(4, 30, 1000), x);
    const std::vector<double> y5 = ctr::filtfilt(ButterworthDesign(5, 30, 1000), x);
    ButterworthFilter<1> f(ButterworthDesign(5, 5, 333));
    for (int i = 0; i < kN; ++i) {
        const std::size_t k = static_cast<std::size_t>(i);
        QVERIFY2(std::abs(y4[k] - filtfilt4[i]) < 1e-12, qPrintable(QString::number(i)));
        QVERIFY2(std::abs(y5[k] - filtfilt5[i]) < 1e-12, qPrintable(QString::number(i)));
        QVERIFY2(std::abs(step(f, x[k]) - causal5[i]) < 1e-12, qPrintable(QString::number(i)));
    }
}

void TestButterworth::invalidArguments_data() {
    QTest::addColumn<int>("order");
    QTest::addColumn<double>("cutoffHz");
    QTest::addColumn<double>("sampleRateHz");
    QTest::addColumn<QString>("name");   // the argument the message must name
    QTest::addColumn<QString>("value");  // and the value it must quote
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    QTest::newRow("order 0") << 0 << 30.0 << 1000.0 << "order"
                             << "got 0";
    QTest::newRow("order 9") << 9 << 30.0 << 1000.0 << "order"
                             << "got 9";
    QTest::newRow("order -1") << -1 << 30.0 << 1000.0 << "order"
                              << "got -1";
    QTest::newRow("fc 0") << 4 << 0.0 << 1000.0 << "cutoff"
                          << "got 0";
    QTest::newRow("fc < 0") << 4 << -30.0 << 1000.0 << "cutoff"
                            << "got -30";
    QTest::newRow("fc = fs/2") << 4 << 500.0 << 1000.0 << "cutoff"
                               << "got 500";
    QTest::newRow("fc > fs/2") << 4 << 600.0 << 1000.0 << "cutoff"
                               << "got 600";
    QTest::newRow("fc NaN") << 4 << nan << 1000.0 << "cutoff"
                            << "got nan";
    QTest::newRow("fc inf") << 4 << inf << 1000.0 << "cutoff"
                            << "got inf";
    QTest::newRow("fs NaN") << 4 << 30.0 << nan << "sample rate"
                            << "got nan";
    QTest::newRow("fs inf") << 4 << 30.0 << inf << "sample rate"
                            << "got inf";
    QTest::newRow("fs 0") << 4 << 30.0 << 0.0 << "sample rate"
                          << "got 0";
    QTest::newRow("fs < 0") << 4 << 30.0 << -1000.0 << "sample rate"
                            << "got -1000";
}

void TestButterworth::invalidArguments() {
    QFETCH(int, order);
    QFETCH(double, cutoffHz);
    QFETCH(double, sampleRateHz);
    QFETCH(QString, name);
    QFETCH(QString, value);
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument,
                             ButterworthDesign(order, cutoffHz, sampleRateHz));
    try {
        ButterworthDesign(order, cutoffHz, sampleRateHz);
    } catch (const std::invalid_argument& e) {
        const QString message = QString::fromUtf8(e.what());
        QVERIFY2(message.contains(name) && message.contains(value), qPrintable(message));
    }
}

// The zero-phase re-estimation's chunk overlap (reestimate.h): from settlingSamples(tol) on, a
// start transient stays below tol; one sample earlier it does not.
void TestButterworth::settlingSamples() {
    QFETCH(int, order);
    QFETCH(double, cutoffHz);
    QFETCH(double, sampleRateHz);
    const ButterworthDesign d(order, cutoffHz, sampleRateHz);
    for (const double tol : {1e-6, 1e-9, 1e-12}) {
        const std::size_t n = d.settlingSamples(tol);
        ButterworthFilter<1> f(d);
        (void)f.process(ButterworthFilter<1>::Sample::Zero());
        double lastAbove = 0, worstAfter = 0;
        for (std::size_t k = 1; k < 8 * n + 100; ++k) {
            const double e = std::abs(f.process(ButterworthFilter<1>::Sample::Ones())(0) - 1.0);
            if (k + 1 == n) lastAbove = e;
            if (k >= n) worstAfter = std::max(worstAfter, e);
        }
        QVERIFY2(worstAfter <= tol, qPrintable(QString("tol %1: %2 after %3").arg(tol).arg(worstAfter).arg(n)));
        QVERIFY2(lastAbove > tol, qPrintable(QString("tol %1: %2 at %3").arg(tol).arg(lastAbove).arg(n - 1)));
    }
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, (void)d.settlingSamples(0));
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, (void)d.settlingSamples(1));
}

QTEST_APPLESS_MAIN(TestButterworth)
#include "tst_butterworth.moc"
