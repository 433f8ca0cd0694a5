#include "export/report.h"

#include <QCryptographicHash>
#include <QDateTime>
#include <QFile>
#include <QFileInfo>
#include <QFontMetricsF>
#include <QPageLayout>
#include <QPageSize>
#include <QPainter>
#include <QPdfWriter>
#include <time.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <mutex>
#include <numbers>
#include <optional>

#include "common/marker_error_figures.h"
#include "ctr/session.h"
#include "ctr/session_registration.h"
#include "export/export_file.h"

namespace ctr::ui {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
/// The calling thread's CPU time, s (on a loaded machine the wall time says little).
double threadCpu() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

QString qs(const std::string& s) { return QString::fromStdString(s); }
QString num(double v, int decimals) { return std::isfinite(v) ? QString::number(v, 'f', decimals) : QString("\u2013"); }
QString mmText(double m, int decimals = 2) { return num(m * 1e3, decimals); }
QString degText(double rad, int decimals = 2) { return num(rad * 180.0 / std::numbers::pi, decimals); }
QString secText(double s) { return num(s, 3); }

/// The stream files a report hashes, in this order (those that exist).
const char* const kHashed[] = {session::kSessionJson, session::kWrenchCsv, session::kConfigCsv,
                               session::kMarkersCsv, session::kEstimatesCsv, session::kEventsCsv};

// ---- layout: a cursor down A4 pages, with a footer on each --------------------------------

class Doc {
public:
    Doc(QPdfWriter& writer, QPainter& p, QString footer)
        : m_writer(writer), m_p(p), m_footer(std::move(footer)) {
        const QRect r = writer.pageLayout().paintRectPixels(writer.resolution());
        m_page = QRectF(0, 0, r.width(), r.height());
        m_footerH = pt(9) * 2.2;
        m_body = m_page.adjusted(0, 0, 0, -m_footerH);
        m_y = m_body.top();
    }

    /// Device pixels of a length in points.
    double pt(double points) const { return points * m_writer.resolution() / 72.0; }
    double width() const { return m_body.width(); }
    int pages() const { return m_pageNo; }

    QFont font(double points, bool bold = false, bool mono = false) const {
        QFont f(mono ? "DejaVu Sans Mono" : "DejaVu Sans");
        if (mono) f.setStyleHint(QFont::Monospace);
        f.setPointSizeF(points);
        f.setBold(bold);
        // No shaping, so no ligatures: "fi" and "ff" stay two letters, and a hash or a file
        // name copied out of the PDF (or read by pdftotext) is what it says.
        f.setStyleStrategy(QFont::PreferNoShaping);
        return f;
    }

    void newPage() {
        finishPage();
        m_writer.newPage();
        m_y = m_body.top();
    }
    /// A new page unless `h` fits below the cursor.
    void need(double h) {
        if (m_y + h > m_body.bottom() && m_y > m_body.top()) newPage();
    }
    void space(double points) { m_y += pt(points); }

    /// A section heading, kept on one page with the first `keep` device pixels that follow.
    void heading(const QString& text, double keep = 0) {
        const QFont f = font(13, true);
        const double h = QFontMetricsF(f, &m_writer).height();
        need(h * 2 + pt(10) + std::max(keep, h * 2));  // a heading never ends a page
        space(6);
        m_p.setFont(f);
        m_p.setPen(Qt::black);
        m_p.drawText(QRectF(m_body.left(), m_y, width(), h), Qt::AlignLeft | Qt::AlignVCenter, text);
        m_y += h;
        m_p.setPen(QPen(QColor(120, 120, 120), pt(0.5)));
        m_p.drawLine(QPointF(m_body.left(), m_y), QPointF(m_body.right(), m_y));
        space(4);
    }

    /// Word-wrapped text; a paragraph taller than the space left is broken at lines.
    void text(const QString& t, double points = 10, bool bold = false, bool mono = false) {
        const QFont f = font(points, bold, mono);
        const QFontMetricsF fm(f, &m_writer);
        m_p.setFont(f);
        m_p.setPen(Qt::black);
        for (const QString& para : t.split('\n')) {
            // Greedy word wrap, so that a paragraph can continue on the next page.
            QStringList lines;
            QString line;
            for (const QString& word : para.split(' ')) {
                const QString tryLine = line.isEmpty() ? word : line + ' ' + word;
                if (!line.isEmpty() && fm.horizontalAdvance(tryLine) > width()) {
                    lines << line;
                    line = word;
                } else {
                    line = tryLine;
                }
            }
            lines << line;
            for (const QString& l : lines) {
                need(fm.height());
                m_p.setFont(f);
                m_p.setPen(Qt::black);
                m_p.drawText(QRectF(m_body.left(), m_y, width(), fm.height()), Qt::AlignLeft | Qt::AlignVCenter,
                             fm.elidedText(l, Qt::ElideRight, width()));
                m_y += fm.height();
            }
        }
        space(2);
    }

    /// Key: value lines, the keys in one column.
    void pairs(const QList<std::pair<QString, QString>>& kv, double keyFraction = 0.3) {
        const QFont f = font(10);
        const QFont fb = font(10, true);
        const QFontMetricsF fm(f, &m_writer);
        const double kw = width() * keyFraction;
        for (const auto& [k, v] : kv) {
            // The value may wrap: measure it.
            const QRectF vr = fm.boundingRect(QRectF(0, 0, width() - kw, 1e6), Qt::TextWordWrap, v);
            const double h = std::max(fm.height(), vr.height());
            need(h);
            m_p.setPen(Qt::black);
            m_p.setFont(fb);
            m_p.drawText(QRectF(m_body.left(), m_y, kw, fm.height()), Qt::AlignLeft | Qt::AlignVCenter, k);
            m_p.setFont(f);
            m_p.drawText(QRectF(m_body.left() + kw, m_y, width() - kw, h), Qt::AlignLeft | Qt::TextWordWrap, v);
            m_y += h;
        }
        space(2);
    }

    /// A table of one-line cells; columns' widths as fractions of the page (they sum to 1).
    /// Rows that do not fit go on over the next page under a repeated header.
    void table(const QStringList& header, const QList<QStringList>& rows, const QList<double>& fractions,
               double points = 9) {
        const QFont f = font(points);
        const QFont fb = font(points, true);
        const QFontMetricsF fm(fb, &m_writer);
        const double h = fm.height() * 1.35;
        const double pad = pt(2);
        // Numbers right-aligned (as the GUI's table), words left; a column is numeric when its
        // first row's cell is, and its header is aligned as its cells.
        const auto numeric = [](const QString& cell) {
            bool isNumber = false;
            cell.toDouble(&isNumber);
            return isNumber || cell == "\u2013";
        };
        QList<bool> rightAligned;
        for (qsizetype c = 0; c < header.size(); ++c)
            rightAligned.push_back(!rows.isEmpty() && c < rows.front().size() && numeric(rows.front()[c]));
        // The header wraps (its words are what is read); cells are one line, elided.
        double headerH = h;
        for (qsizetype c = 0; c < header.size() && c < fractions.size(); ++c)
            headerH = std::max(headerH, fm.boundingRect(QRectF(0, 0, width() * fractions[c] - 2 * pad, 1e6), Qt::TextWordWrap, header[c]).height() + (h - fm.height()));
        const auto drawRow = [&](const QStringList& cells, bool isHeader) {
            double x = m_body.left();
            const double rh = isHeader ? headerH : h;
            m_p.setFont(isHeader ? fb : f);
            m_p.setPen(Qt::black);
            if (isHeader) m_p.fillRect(QRectF(m_body.left(), m_y, width(), rh), QColor(230, 230, 230));
            for (qsizetype c = 0; c < cells.size() && c < fractions.size(); ++c) {
                const double w = width() * fractions[c];
                const QRectF cell(x + pad, m_y, w - 2 * pad, rh);
                const Qt::Alignment a = (c < rightAligned.size() && rightAligned[c] && (isHeader || numeric(cells[c])))
                                            ? Qt::AlignRight : Qt::AlignLeft;
                if (isHeader)
                    m_p.drawText(cell, a | Qt::AlignVCenter | Qt::TextWordWrap, cells[c]);
                else
                    m_p.drawText(cell, a | Qt::AlignVCenter,
                                 QFontMetricsF(m_p.font(), &m_writer).elidedText(cells[c], Qt::ElideRight, cell.width()));
                x += w;
            }
            m_y += rh;
            m_p.setPen(QPen(QColor(200, 200, 200), pt(0.3)));
            m_p.drawLine(QPointF(m_body.left(), m_y), QPointF(m_body.right(), m_y));
        };
        need(headerH + h * static_cast<double>(std::min<qsizetype>(3, rows.size())));
        drawRow(header, true);
        for (const QStringList& r : rows) {
            if (m_y + h > m_body.bottom()) {
                newPage();
                drawRow(header, true);
            }
            drawRow(r, false);
        }
        space(4);
    }

    /// A block of height h (device pixels) painted by `paint` into its rectangle.
    void block(double h, const std::function<void(const QRectF&)>& paint) {
        need(h);
        const QRectF r(m_body.left(), m_y, width(), h);
        m_p.save();
        paint(r);
        m_p.restore();
        m_y += h;
        space(4);
    }

    void finishPage() {
        ++m_pageNo;
        const QFont f = font(8);
        m_p.save();
        m_p.setFont(f);
        m_p.setPen(QColor(90, 90, 90));
        const QRectF r(m_page.left(), m_page.bottom() - m_footerH * 0.6, m_page.width(), m_footerH * 0.6);
        m_p.drawLine(QPointF(r.left(), r.top()), QPointF(r.right(), r.top()));
        m_p.drawText(r, Qt::AlignLeft | Qt::AlignVCenter, m_footer);
        m_p.drawText(r, Qt::AlignRight | Qt::AlignVCenter, QString("page %1").arg(m_pageNo));
        m_p.restore();
    }

    QPainter& painter() { return m_p; }

private:
    QPdfWriter& m_writer;
    QPainter& m_p;
    QString m_footer;
    QRectF m_page, m_body;
    double m_footerH = 0, m_y = 0;
    int m_pageNo = 0;
};

/// Progress in per mille over weighted stages, from any thread.
class Progress {
public:
    explicit Progress(const session::RunControl& c) : m_c(c) {}
    void set(double fraction) {
        if (!m_c.progress) return;
        const auto pm = static_cast<std::size_t>(std::clamp(fraction, 0.0, 1.0) * 1000.0);
        std::lock_guard lock(m_mutex);
        if (pm <= m_last && !(pm == 1000 && m_last != 1000)) return;
        m_last = pm;
        m_c.progress(pm, 1000);
    }
    bool cancelled() const { return m_c.cancel && m_c.cancel->load(std::memory_order_relaxed); }

private:
    const session::RunControl& m_c;
    std::mutex m_mutex;
    std::size_t m_last = 0;
};

struct Hashes {
    QList<std::pair<QString, QString>> files;  ///< name, hex (or the reason)
    qint64 bytes = 0;
    QString error;
};

QString noteOf(const session::SessionEvent& e) {
    QString m = qs(e.message);
    if (e.values) {
        const Wrench& w = *e.values;
        m += QString(" [f %1, %2, %3 N; m %4, %5, %6 N\u00b7m]")
                 .arg(num(w.force.x(), 4), num(w.force.y(), 4), num(w.force.z(), 4), num(w.moment.x(), 5),
                      num(w.moment.y(), 5), num(w.moment.z(), 5));
    }
    return m;
}

QString matrixText(const Mat3& R) {
    QStringList rows;
    for (int i = 0; i < 3; ++i) rows << QString("[%1 %2 %3]").arg(num(R(i, 0), 4), num(R(i, 1), 4), num(R(i, 2), 4));
    return rows.join(' ');
}
QString vecMm(const Vec3& v) { return QString("(%1, %2, %3) mm").arg(mmText(v.x()), mmText(v.y()), mmText(v.z())); }

}  // namespace

QString reportCameraName(ReportCamera c) {
    switch (c) {
        case ReportCamera::Iso: return "iso";
        case ReportCamera::Front: return "front";
        case ReportCamera::Side: return "side";
        case ReportCamera::Top: return "top";
    }
    return "iso";
}

QString fileSha256(const QString& path, QString* error, const std::function<bool(qint64)>& onChunk) {
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly)) {
        if (error) *error = path + ": " + f.errorString();
        return {};
    }
    QCryptographicHash h(QCryptographicHash::Sha256);
    QByteArray buf(1 << 20, Qt::Uninitialized);
    for (;;) {
        const qint64 n = f.read(buf.data(), buf.size());
        if (n < 0) {
            if (error) *error = path + ": " + f.errorString();
            return {};
        }
        if (n == 0) break;
        h.addData(QByteArrayView(buf.constData(), n));
        if (onChunk && !onChunk(n)) {
            if (error) *error = "cancelled";
            return {};
        }
    }
    return QString::fromLatin1(h.result().toHex());
}

Chart errorTimeChart(const session::SessionEvaluation& e, const QString& label) {
    Chart c;
    c.title = "Marker error vs time";
    c.xAxis.label = "time (s)";
    c.yAxis.label = "error (mm)";
    ChartSeries mean{label + ": backbone mean", {}, {}, seriesColor(0), false, false};
    ChartSeries tip{label + ": tip", {}, {}, seriesColor(1), false, false};
    for (std::size_t i = 0; i < e.frames.size() && i < e.t.size(); ++i) {
        mean.x.push_back(e.t[i]);
        mean.y.push_back(e.frames[i].mean_m * 1e3);
        tip.x.push_back(e.t[i]);
        tip.y.push_back(e.frames[i].tip_m * 1e3);
    }
    c.series = {mean, tip};
    // The error axis from 0: a distance, whose size against zero is what is read.
    const AxisTicks y = chartAxis(c, false);
    c.yAxis.min = 0;
    c.yAxis.max = y.hi > 0 ? y.hi : 1;
    return c;
}

bool writeSessionReport(const ReportRequest& request, const session::RunControl& control, QString* error,
                        ReportSummary* summaryOut) {
    const auto t0 = Clock::now();
    const auto fail = [&](const QString& why) {
        if (error) *error = why;
        return false;
    };
    ReportSummary summary;
    Progress progress(control);

    // ---- the session, the range ---------------------------------------------------------
    std::optional<session::Session> s;
    try {
        s.emplace(QFile::encodeName(request.sessionDir).toStdString());
        if (!s->indexesComplete()) s->buildIndexes({}, false);  // a report only reads: no sidecar
    } catch (const std::exception& e) {
        return fail(QString::fromLocal8Bit(e.what()));
    }
    const session::SessionInfo& info = s->info();
    const double first = s->wrench().firstT(), last = s->wrench().lastT();
    if (s->wrench().rowCount() == 0) return fail(request.sessionDir + ": wrench.csv has no rows");
    const double fromT = std::isnan(request.fromT) ? first : request.fromT;
    const double toT = std::isnan(request.toT) ? last : request.toT;
    if (!std::isfinite(fromT) || !std::isfinite(toT) || fromT > toT)
        return fail(QString("the range [%1, %2] s is empty or reversed").arg(fromT).arg(toT));
    if (toT < first || fromT > last)
        return fail(QString("the range [%1, %2] s is outside the session's [%3, %4] s")
                        .arg(secText(fromT), secText(toT), secText(first), secText(last)));
    std::vector<double> views = request.views.empty() ? std::vector<double>{0.5 * (fromT + toT)} : request.views;
    for (double v : views)
        if (!std::isfinite(v) || v < first || v > last)
            return fail(QString("the view time %1 s is outside the session's [%2, %3] s").arg(v).arg(secText(first), secText(last)));
    summary.fromT = fromT;
    summary.toT = toT;

    // ---- the hashes (on a second thread) while the evaluation runs ----------------------
    const QString dir = request.sessionDir;
    qint64 totalBytes = 0;
    for (const char* name : kHashed) {
        const QFileInfo fi(dir + "/" + name);
        if (fi.isFile()) totalBytes += fi.size();
    }
    std::atomic<qint64> hashedBytes{0};
    std::atomic<std::size_t> framesDone{0}, framesTotal{1};
    const auto report = [&] {
        // Hashing weighs its bytes, the evaluation about 3 MB a frame-thousand; 10 % for paint.
        const double h = totalBytes > 0 ? static_cast<double>(hashedBytes.load()) / static_cast<double>(totalBytes) : 1.0;
        const double e = static_cast<double>(framesDone.load()) / static_cast<double>(std::max<std::size_t>(1, framesTotal.load()));
        progress.set(0.9 * (0.5 * h + 0.5 * e));
    };
    const auto hashStart = Clock::now();
    std::atomic<double> hashSeconds{0}, hashCpu{0};
    auto hashJob = std::async(std::launch::async, [&]() {
        const double cpu0 = threadCpu();
        Hashes out;
        for (const char* name : kHashed) {
            const QString path = dir + "/" + name;
            if (!QFileInfo(path).isFile()) continue;
            QString why;
            const QString hex = fileSha256(path, &why, [&](qint64 n) {
                hashedBytes += n;
                report();
                return !progress.cancelled();
            });
            if (hex.isEmpty()) {
                out.error = why;
                break;
            }
            out.files.push_back({name, hex});
            out.bytes += QFileInfo(path).size();
        }
        hashSeconds = since(hashStart);
        hashCpu = threadCpu() - cpu0;
        return out;
    });

    const auto evalStart = Clock::now();
    const double evalCpu0 = threadCpu();
    std::optional<session::SessionEvaluation> evaluation;
    QString noEvaluation;
    bool cancelled = false;
    try {
        if (!QFileInfo(dir + "/" + session::kMarkersCsv).isFile()) {
            noEvaluation = "The session has no markers (markers.csv): no marker error table.";
        } else {
            session::ReestimateSettings settings = session::settingsOf(*s);
            settings.fromT = fromT;
            settings.toT = toT;
            session::RunControl rc;
            rc.cancel = control.cancel;
            rc.progress = [&](std::size_t done, std::size_t total) {
                framesTotal = total;
                framesDone = done;
                report();
            };
            evaluation = session::evaluateSession(*s, settings, session::correspondenceOf(info), std::nullopt, rc);
            if (evaluation->run.cancelled) cancelled = true;
        }
    } catch (const std::exception& e) {
        noEvaluation = QString("No marker error table: %1").arg(QString::fromLocal8Bit(e.what()));
        evaluation.reset();
    }
    framesDone = framesTotal.load();
    summary.evaluationSeconds = since(evalStart);
    summary.evaluationCpuSeconds = threadCpu() - evalCpu0;
    const Hashes hashes = hashJob.get();
    summary.hashSeconds = hashSeconds;
    summary.hashCpuSeconds = hashCpu;
    report();
    if (cancelled || progress.cancelled()) return fail("cancelled");
    if (!hashes.error.isEmpty()) return fail(hashes.error);

    std::vector<session::SessionEvent> events;
    std::optional<session::ConfigurationTrack> track;
    QString noTrack;
    try {
        events = s->readEvents();
        track = session::ConfigurationTrack::read(*s);
    } catch (const std::exception& e) {
        noTrack = QString::fromLocal8Bit(e.what());
    }

    // ---- the document ---------------------------------------------------------------------
    const auto paintStart = Clock::now();
    const double paintCpu0 = threadCpu();
    const QString sessionName = QFileInfo(dir).fileName();
    const QString made = QDateTime::currentDateTimeUtc().toString("yyyy-MM-dd HH:mm 'UTC'");
    const bool ok = writeFileAtomically(request.outPath, [&](QIODevice& device, QString* why) -> bool {
        QPdfWriter writer(&device);
        writer.setPageSize(QPageSize(QPageSize::A4));
        writer.setPageMargins(QMarginsF(15, 15, 15, 12), QPageLayout::Millimeter);
        writer.setResolution(request.resolutionDpi);
        writer.setTitle("ctrsense report: " + sessionName);
        writer.setCreator("ctrsense " + request.ctrsenseVersion);
        QPainter p;
        if (!p.begin(&writer)) {
            *why = "cannot start the PDF";
            return false;
        }
        Doc doc(writer, p, QString("ctrsense %1 \u00b7 %2 \u00b7 report of %3").arg(request.ctrsenseVersion, sessionName, made));

        // Title block: the session's identity.
        doc.text("Session report: " + sessionName, 18, true);
        doc.pairs({{"folder", QFileInfo(dir).absoluteFilePath()},
                   {"start (UTC)", qs(info.startUtc)},
                   {"range", QString("%1 s to %2 s (session %3 s to %4 s)").arg(secText(fromT), secText(toT), secText(first), secText(last))},
                   {"recorded with", "ctrsense " + qs(info.ctrsenseVersion)},
                   {"report by", "ctrsense " + request.ctrsenseVersion + ", " + made},
                   {"notes", info.notes.empty() ? QString("\u2013") : qs(info.notes)}});
        doc.heading("Files (SHA-256)");
        QList<QStringList> hashRows;
        for (const auto& [name, hex] : hashes.files)
            hashRows.push_back({name, QString::number(QFileInfo(dir + "/" + name).size()), hex});
        doc.table({"file", "bytes", "SHA-256"}, hashRows, {0.16, 0.14, 0.70}, 8);

        // The robot.
        const Robot& robot = info.robot;
        doc.heading("Robot: " + qs(robot.name));
        QList<QStringList> tubes;
        for (int i = 0; i < robot.tubeCount(); ++i) {
            const Tube& t = robot.tubes[static_cast<std::size_t>(i)];
            tubes.push_back({QString("%1 %2").arg(i + 1).arg(qs(t.name)), mmText(t.outerDiameter), mmText(t.innerDiameter),
                             mmText(t.straightLength), mmText(t.curvedLength), mmText(t.length()), num(t.curvature, 3),
                             num(t.youngsModulus * 1e-9, 3), num(t.shearModulus() * 1e-9, 3), num(t.poissonRatio, 3),
                             num(t.density, 0)});
        }
        doc.table({"tube", "OD (mm)", "ID (mm)", "straight (mm)", "curved (mm)", "length (mm)", "curvature (1/m)", "E (GPa)",
                   "G (GPa)", "\u03bd", "\u03c1 (kg/m\u00b3)"},
                  tubes, {0.16, 0.075, 0.075, 0.09, 0.09, 0.09, 0.1, 0.075, 0.075, 0.06, 0.11}, 8);
        doc.pairs({{"base position", vecMm(robot.X_WB.p)},
                   {"base rotation R_WB", matrixText(robot.X_WB.R)},
                   {"gravity (W)", QString("(%1, %2, %3) m/s\u00b2").arg(num(robot.gravity_W.x(), 3), num(robot.gravity_W.y(), 3), num(robot.gravity_W.z(), 3))}});

        doc.heading("Rig, devices and sensor calibration");
        QList<std::pair<QString, QString>> rig{{"rig", info.rigName.empty() ? QString("\u2013") : qs(info.rigName)}};
        for (const session::DeviceDescription& d : info.devices) {
            QStringList roles;
            for (const std::string& r : d.roles) roles << qs(r);
            rig.push_back({"device " + qs(d.name), QString("%1, %2 (%3)").arg(qs(d.kind), qs(d.uri), roles.join(", "))});
        }
        const SensorCalibration& c = robot.sensor;
        rig.push_back({"sensor rotation R_BS", matrixText(c.R_BS)});
        rig.push_back({"sensor origin p_BS", vecMm(c.p_BS)});
        rig.push_back({"sensor tare (S)", QString("f (%1, %2, %3) N, m (%4, %5, %6) N\u00b7m")
                                              .arg(num(c.tare_S.force.x(), 4), num(c.tare_S.force.y(), 4), num(c.tare_S.force.z(), 4),
                                                   num(c.tare_S.moment.x(), 5), num(c.tare_S.moment.y(), 5), num(c.tare_S.moment.z(), 5))});
        doc.pairs(rig);

        doc.heading("Estimator settings");
        const session::EstimatorDescription& e = info.estimator;
        doc.pairs({{"model", qs(e.model)},
                   {"scheme", qs(e.scheme)},
                   {"links", QString::number(e.links)},
                   {"gravity", e.gravity ? "on" : "off"},
                   {"filter", e.filterOn ? QString("Butterworth order %1, cutoff %2 Hz").arg(e.filterOrder).arg(e.filterCutoffHz) : QString("off")},
                   {"wrench rate", e.sampleRateHz > 0 ? QString("%1 Hz").arg(e.sampleRateHz) : QString("unknown")},
                   {"marker frame", qs(info.markerFrame)},
                   {"registration", info.registration
                                        ? QString("%1, rms residual %2 mm, from %3 s to %4 s")
                                              .arg(qs(info.registration->method), mmText(info.registration->rmsResidualM, 3),
                                                   secText(info.registration->fromT), secText(info.registration->toT))
                                        : QString("none")}});

        // The configuration range: every row in the range and the one in force at its start.
        doc.heading("Configuration range");
        if (track && track->size() > 0) {
            const std::vector<double>& tt = track->times();
            const int n = robot.tubeCount();
            std::vector<double> aLo(static_cast<std::size_t>(n), INFINITY), aHi(static_cast<std::size_t>(n), -INFINITY);
            std::vector<double> bLo = aLo, bHi = aHi;
            std::size_t rows = 0;
            const auto take = [&](const Configuration& q) {
                ++rows;
                for (int i = 0; i < n && i < q.tubeCount; ++i) {
                    const auto k = static_cast<std::size_t>(i);
                    aLo[k] = std::min(aLo[k], q.alpha[k]);
                    aHi[k] = std::max(aHi[k], q.alpha[k]);
                    bLo[k] = std::min(bLo[k], q.beta[k]);
                    bHi[k] = std::max(bHi[k], q.beta[k]);
                }
            };
            take(track->at(fromT));
            for (std::size_t i = static_cast<std::size_t>(std::upper_bound(tt.begin(), tt.end(), fromT) - tt.begin());
                 i < tt.size() && tt[i] <= toT; ++i)
                take(track->at(tt[i]));
            QList<QStringList> q;
            for (int i = 0; i < n; ++i) {
                const auto k = static_cast<std::size_t>(i);
                q.push_back({QString("%1 %2").arg(i + 1).arg(qs(robot.tubes[k].name)), degText(aLo[k]), degText(aHi[k]),
                             mmText(bLo[k]), mmText(bHi[k])});
            }
            doc.table({"tube", "alpha min (\u00b0)", "alpha max (\u00b0)", "beta min (mm)", "beta max (mm)"}, q,
                      {0.28, 0.18, 0.18, 0.18, 0.18});
            doc.text(QString("%1 configuration rows (config.csv), the one in force at %2 s included.").arg(rows).arg(secText(fromT)), 9);
        } else {
            doc.text("No configuration range: " + (noTrack.isEmpty() ? QString("config.csv has no rows") : noTrack));
        }

        // 3D views: each time from both cameras, side by side.
        const double gap = doc.pt(6);
        const double vw = (doc.width() - gap) / 2;
        const double vh = vw * request.viewPixels.height() / std::max(1, request.viewPixels.width());
        const double caption = doc.pt(14);
        doc.heading("3D views", vh + caption);
        for (double t : views) {
            if (progress.cancelled()) {
                *why = "cancelled";
                return false;
            }
            doc.block(vh + caption, [&](const QRectF& r) {
                for (int k = 0; k < 2; ++k) {
                    const QRectF cell(r.left() + k * (vw + gap), r.top(), vw, vh);
                    const QImage img = request.scene ? request.scene(t, request.cameras[static_cast<std::size_t>(k)], request.viewPixels) : QImage();
                    p.setPen(QColor(160, 160, 160));
                    p.drawRect(cell);
                    if (!img.isNull()) {
                        const QSizeF fit = QSizeF(img.size()).scaled(cell.size(), Qt::KeepAspectRatio);
                        p.drawImage(QRectF(cell.center() - QPointF(fit.width() / 2, fit.height() / 2), fit), img);
                    } else {
                        p.setFont(doc.font(10));
                        p.drawText(cell, Qt::AlignCenter, request.scene ? "no view" : "no 3D renderer");
                    }
                    p.setPen(Qt::black);
                    p.setFont(doc.font(9));
                    p.drawText(QRectF(cell.left(), cell.bottom(), cell.width(), caption), Qt::AlignCenter,
                               QString("t = %1 s, %2 camera").arg(secText(t), reportCameraName(request.cameras[static_cast<std::size_t>(k)])));
                }
            });
        }

        // Wrench plots.
        doc.heading(QString("Wrench from %1 s to %2 s").arg(secText(fromT), secText(toT)), request.wrenchPlots ? doc.width() * 0.8 : 0);
        if (request.wrenchPlots) {
            doc.block(doc.width() * 0.8, [&](const QRectF& r) { request.wrenchPlots(p, r, fromT, toT); });
        } else {
            doc.text("No wrench plotter was given.");
        }

        // Markers: the GUI table's rows and figures.
        doc.heading("Marker errors (Table 5)");
        if (evaluation) {
            const session::SessionEvaluation& ev = *evaluation;
            const std::vector<EntryFigures> fig = entryFigures(ev);
            const auto mm = [](double v) { return QString::fromStdString(formatMm(v)); };
            QList<QStringList> rows;
            for (std::size_t k = 0; k < ev.correspondence.size(); ++k)
                rows.push_back({qs(ev.correspondence[k].name), mm(ev.correspondence[k].sFromTipM * 1e3), mm(fig[k].mean_mm),
                                mm(fig[k].max_mm), QString::number(fig[k].count)});
            if (const int tip = tipEntry(ev.correspondence); tip >= 0) {
                const MarkerCorrespondence& tc = ev.correspondence[static_cast<std::size_t>(tip)];
                rows.push_back({QString("tip (%1)").arg(qs(tc.name)), mm(tc.sFromTipM * 1e3), mm(ev.summary.mae_tip_mm),
                                mm(ev.summary.max_tip_mm), QString::number(ev.summary.tip_count)});
            }
            doc.text("recorded: " + qs(summaryText(ev.summary)), 10, true);
            if (ev.framesWithoutEstimate > 0) {
                QStringList reasons;
                for (const auto& [reason, n] : ev.noEstimate) reasons << QString("%1 %2").arg(n).arg(qs(reason));
                doc.text(QString("%1 marker frames without an estimate: %2").arg(ev.framesWithoutEstimate).arg(reasons.join(", ")), 9);
            }
            doc.table({"marker", "s from tip (mm)", "mean (mm)", "max (mm)", "count"}, rows, {0.28, 0.18, 0.18, 0.18, 0.18});
            doc.block(doc.width() * 0.5, [&](const QRectF& r) {
                p.setFont(doc.font(9));
                paintChart(p, r, errorTimeChart(ev, "recorded"));
            });
        } else {
            doc.text(noEvaluation);
        }

        // Events in the range.
        doc.heading("Events");
        QList<QStringList> ev;
        for (const session::SessionEvent& event : events)
            if (event.t >= fromT && event.t <= toT)
                ev.push_back({secText(event.t), qs(event.kind), qs(event.source), noteOf(event)});
        if (ev.isEmpty())
            doc.text("No events in the range.");
        else
            doc.table({"t (s)", "kind", "source", "message"}, ev, {0.11, 0.09, 0.15, 0.65}, 8);

        doc.finishPage();
        summary.pages = doc.pages();
        if (!p.end()) {
            *why = "the PDF could not be finished";
            return false;
        }
        return true;
    }, error);
    if (!ok) return false;
    summary.evaluated = evaluation.has_value();
    if (evaluation) summary.markers = evaluation->summary;
    summary.paintSeconds = since(paintStart);
    summary.paintCpuSeconds = threadCpu() - paintCpu0;
    summary.seconds = since(t0);
    progress.set(1.0);
    if (summaryOut) *summaryOut = summary;
    return true;
}

}  // namespace ctr::ui
