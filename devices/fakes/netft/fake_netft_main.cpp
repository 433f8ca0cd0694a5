// ctrsense-fake-netft: a fake ATI Net F/T sensor on 127.0.0.1 (ctr/devices/fake_netft.h), so that
// `netft://127.0.0.1:PORT?...` works without hardware. Runs until interrupted (Ctrl-C).
//
//   ctrsense-fake-netft [--port 49152] [--rate 7000] [--calibration-port N]
//                       [--counts-per-force 1000000] [--counts-per-torque 1000000]
//                       [--first-sequence 1] [--status 0] [--drop-every N]
//                       [--silent-after S --silent-for S]
#include <QCommandLineParser>
#include <QCoreApplication>
#include <QTextStream>
#include <QTimer>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>

#include "ctr/devices/fake_netft.h"

namespace {
std::atomic<bool> g_quit{false};
void onSignal(int) {
    g_quit.store(true);
}
}  // namespace

int main(int argc, char** argv) {
    QCoreApplication app(argc, argv);
    QCoreApplication::setApplicationName(QStringLiteral("ctrsense-fake-netft"));
    QCommandLineParser p;
    p.setApplicationDescription(QStringLiteral(
        "A fake ATI Net F/T sensor on 127.0.0.1: RDT over UDP (and READCALINFO over TCP with "
        "--calibration-port), for ctrsense's netft:// device without hardware."));
    p.addHelpOption();
    const QCommandLineOption port({QStringLiteral("port")},
                                  QStringLiteral("RDT UDP port (0: any free one)."),
                                  QStringLiteral("port"), QStringLiteral("49152"));
    const QCommandLineOption rate({QStringLiteral("rate")}, QStringLiteral("Records per second."),
                                  QStringLiteral("hz"), QStringLiteral("7000"));
    const QCommandLineOption calPort(
        {QStringLiteral("calibration-port")},
        QStringLiteral("Serve READCALINFO over TCP on this port (0: any free one)."),
        QStringLiteral("port"));
    const QCommandLineOption cpf({QStringLiteral("counts-per-force")},
                                 QStringLiteral("Counts per newton."), QStringLiteral("n"),
                                 QStringLiteral("1000000"));
    const QCommandLineOption cpt({QStringLiteral("counts-per-torque")},
                                 QStringLiteral("Counts per newton-metre."), QStringLiteral("n"),
                                 QStringLiteral("1000000"));
    const QCommandLineOption firstSeq({QStringLiteral("first-sequence")},
                                      QStringLiteral("rdt_sequence of a stream's first record "
                                                     "(4294967200 shows the wrap)."),
                                      QStringLiteral("n"), QStringLiteral("1"));
    const QCommandLineOption status(
        {QStringLiteral("status")},
        QStringLiteral("Status word of every record (e.g. 0x80010000)."), QStringLiteral("word"),
        QStringLiteral("0"));
    const QCommandLineOption dropEvery({QStringLiteral("drop-every")},
                                       QStringLiteral("Drop one record in every N."),
                                       QStringLiteral("n"), QStringLiteral("0"));
    const QCommandLineOption silentAfter({QStringLiteral("silent-after")},
                                         QStringLiteral("Go silent (power off) after S seconds."),
                                         QStringLiteral("s"));
    const QCommandLineOption silentFor({QStringLiteral("silent-for")},
                                       QStringLiteral("Stay silent S seconds, then come back."),
                                       QStringLiteral("s"), QStringLiteral("3"));
    p.addOptions(
        {port, rate, calPort, cpf, cpt, firstSeq, status, dropEvery, silentAfter, silentFor});
    p.process(app);

    QTextStream err(stderr);
    bool ok = true;
    auto number = [&](const QCommandLineOption& o, double lo, double hi) {
        bool good = false;
        const QString text = p.value(o);
        const double v = text.startsWith(QStringLiteral("0x"))
                             ? double(text.mid(2).toULongLong(&good, 16))
                             : text.toDouble(&good);
        if (!good || !(v >= lo && v <= hi)) {
            err << "ctrsense-fake-netft: --" << o.names().first() << " '" << text
                << "' is not a number in " << lo << ".." << hi << "\n";
            ok = false;
        }
        return v;
    };
    ctr::devices::FakeNetFtOptions o;
    o.port = static_cast<std::uint16_t>(number(port, 0, 65535));
    o.rateHz = number(rate, 1, 100000);
    o.countsPerForce = number(cpf, 1, 1e9);
    o.countsPerTorque = number(cpt, 1, 1e9);
    o.firstSequence = static_cast<std::uint32_t>(number(firstSeq, 0, 4294967295.0));
    const auto statusWord = static_cast<std::uint32_t>(number(status, 0, 4294967295.0));
    const auto every = static_cast<int>(number(dropEvery, 0, 1e9));
    if (p.isSet(calPort)) {
        o.calibrationServer = true;
        o.calibrationPort = static_cast<std::uint16_t>(number(calPort, 0, 65535));
    }
    const double silentAt = p.isSet(silentAfter) ? number(silentAfter, 0, 1e6) : -1;
    const double silentS = number(silentFor, 0, 1e6);
    if (!ok) return 2;

    std::unique_ptr<ctr::devices::FakeNetFt> fake;
    try {
        fake = std::make_unique<ctr::devices::FakeNetFt>(o);
    } catch (const ctr::devices::FakeNetFt::Error& e) {
        err << "ctrsense-fake-netft: " << e.what() << "\n";
        return 1;
    }
    fake->setStatus(statusWord);
    QTextStream out(stdout);
    out << "fake Net F/T on udp 127.0.0.1:" << fake->port();
    if (o.calibrationServer) out << ", READCALINFO on tcp 127.0.0.1:" << fake->calibrationPort();
    out << "\n  netft://127.0.0.1:" << fake->port()
        << "?rate_hz=" << QString::number(o.rateHz, 'g', 15)
        << "&counts_per_force=" << QString::number(o.countsPerForce, 'g', 15)
        << "&counts_per_torque=" << QString::number(o.countsPerTorque, 'g', 15);
    if (o.calibrationServer)
        out << "&read_calibration=1&calibration_port=" << fake->calibrationPort();
    out << Qt::endl;

    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    QTimer quit;
    QObject::connect(&quit, &QTimer::timeout, &app, [] {
        if (g_quit.load()) QCoreApplication::quit();
    });
    quit.start(50);
    // --drop-every: one record in N, asked for at the rate the records go out.
    QTimer drop;
    if (every > 0) {
        const int periodMs = std::max(1, static_cast<int>(1000.0 * every / o.rateHz));
        QObject::connect(&drop, &QTimer::timeout, &app, [&] { fake->dropNext(1); });
        drop.start(periodMs);
    }
    if (silentAt >= 0) {
        QTimer::singleShot(static_cast<int>(silentAt * 1000), &app, [&] {
            out << "silent for " << silentS << " s" << Qt::endl;
            fake->setSilent(true);
            QTimer::singleShot(static_cast<int>(silentS * 1000), &app, [&] {
                out << "back" << Qt::endl;
                fake->setSilent(false);
            });
        });
    }
    const int rc = app.exec();
    const auto c = fake->counts();
    out << "sent " << c.sent << " records, " << c.starts << " starts, " << c.stops << " stops, "
        << c.dropped << " dropped" << Qt::endl;
    return rc;
}
