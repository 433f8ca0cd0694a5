#pragma once
// Runs the built ctrsense-cli (CTRSENSE_CLI) as a process, for the app tests.

#include <QProcess>
#include <QString>
#include <QStringList>

namespace ctr::test {

struct CliResult {
    bool finished = false;
    QProcess::ExitStatus exitStatus = QProcess::CrashExit;
    int exitCode = -1;
    QByteArray out, err;

    bool ranNormally() const { return finished && exitStatus == QProcess::NormalExit; }
};

inline CliResult runCli(const QStringList& args) {
    QProcess p;
    p.start(QStringLiteral(CTRSENSE_CLI), args);
    CliResult r;
    if (!p.waitForStarted(30000)) return r;
    r.finished = p.waitForFinished(120000);
    r.exitStatus = p.exitStatus();
    r.exitCode = p.exitCode();
    r.out = p.readAllStandardOutput();
    r.err = p.readAllStandardError();
    return r;
}

inline QString resourceRobot(const char* file) {
    return QStringLiteral(CTRSENSE_SOURCE_DIR "/resources/robots/") + QLatin1String(file);
}

}  // namespace ctr::test
