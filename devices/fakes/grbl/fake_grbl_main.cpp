// ctrsense-fake-grbl: the fake GRBL 1.1h of the tests (ctr/devices/fake_grbl.h) as a program, so
// that grbl://PATH works without hardware. It opens a pseudo-terminal, links its slave at PATH
// and serves it until SIGINT or SIGTERM:
//
//     ctrsense-fake-grbl --link /tmp/grbl0 [--axes 3] [--homing-lock] [--no-homing] [--wpos]
//     ctrsense --rig ...   (or ctrsense-cli drive --drive grbl:///tmp/grbl0 --home)
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "ctr/devices/fake_grbl.h"

namespace {

int usage(const char* why) {
    std::fprintf(stderr,
                 "ctrsense-fake-grbl: %s\n"
                 "usage: ctrsense-fake-grbl --link PATH [--axes 3..6] [--homing-lock] "
                 "[--no-homing] [--wpos] [--line-delay-ms N]\n"
                 "  --link PATH       symlink to the pseudo-terminal (grbl://PATH)\n"
                 "  --axes N          axes X Y Z [A B C] (default 3)\n"
                 "  --homing-lock     boot in Alarm until $H or $X\n"
                 "  --no-homing       $H answers error:5 (homing disabled)\n"
                 "  --wpos            report WPos and WCO instead of MPos\n"
                 "  --line-delay-ms N time to process each line (default 0)\n",
                 why);
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    ctr::test::FakeGrblOptions options;
    std::string link;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
        if (a == "--link") {
            const char* v = value();
            if (!v) return usage("--link needs a path");
            link = v;
        } else if (a == "--axes") {
            const char* v = value();
            const int n = v ? std::atoi(v) : 0;
            if (n < 3 || n > 6) return usage("--axes takes 3..6");
            options.axes = n;
        } else if (a == "--homing-lock") {
            options.homingLock = true;
        } else if (a == "--no-homing") {
            options.homingEnabled = false;
        } else if (a == "--wpos") {
            options.statusFields = {"WPos", "FS", "WCO"};
        } else if (a == "--line-delay-ms") {
            const char* v = value();
            if (!v) return usage("--line-delay-ms needs a number");
            options.lineDelayNs = static_cast<std::int64_t>(std::atof(v) * 1e6);
        } else if (a == "--help" || a == "-h") {
            usage("a GRBL 1.1h emulator on a pseudo-terminal");
            return 0;
        } else {
            return usage(("unknown option " + a).c_str());
        }
    }
    if (link.empty()) return usage("--link PATH is required");

    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);  // before the fake's thread exists

    ctr::test::FakeGrbl grbl(options);
    std::string error;
    if (!grbl.start(link, &error)) {
        std::fprintf(stderr, "ctrsense-fake-grbl: %s\n", error.c_str());
        return 1;
    }
    std::printf("fake GRBL 1.1h on %s, linked at %s (grbl://%s); Ctrl-C ends it\n",
                grbl.slavePath().c_str(), link.c_str(), link.c_str());
    std::fflush(stdout);
    int sig = 0;
    sigwait(&signals, &sig);
    grbl.stop();
    std::printf(
        "fake GRBL: %zu lines, at most %zu of 128 receive-buffer bytes used, %lld "
        "overruns\n",
        grbl.lines().size(), grbl.maxRxBytes(), static_cast<long long>(grbl.overruns()));
    return 0;
}
