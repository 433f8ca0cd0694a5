#pragma once
// What every fuzz target shares: a property check that reports and aborts (libFuzzer then saves
// the input as crash-<sha1>), and the rules for the messages of our exceptions.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#define FUZZ_CHECK(cond, ...)                                                              \
    do {                                                                                   \
        if (!(cond)) {                                                                     \
            std::fprintf(stderr, "\n%s:%d: property failed: %s\n  ", __FILE__, __LINE__, \
                         #cond);                                                           \
            std::fprintf(stderr, __VA_ARGS__);                                             \
            std::fprintf(stderr, "\n");                                                    \
            std::abort();                                                                  \
        }                                                                                  \
    } while (0)

namespace ctr_fuzz {

/// A message that quotes outside text must stay one short printable line (issue 8: values are
/// quoted as short escaped excerpts, ctr/text.h): no control bytes, no terminal escapes, no
/// 100 KB of the user's input. Bytes >= 0x80 are allowed: our own texts say "N·m".
inline bool isShortLine(std::string_view message, std::size_t maxBytes) {
    if (message.size() > maxBytes) return false;
    for (char ch : message) {
        const auto c = static_cast<unsigned char>(ch);
        if (c < 0x20 || c == 0x7f) return false;
    }
    return true;
}

/// Where targets that read files put them: $FUZZ_SCRATCH, else /dev/shm (memory: a file
/// truncated and rewritten on ext4 is flushed to disk at close, which made every run wait for
/// the disk), else $TMPDIR or /tmp.
inline std::string scratchDir() {
    if (const char* dir = std::getenv("FUZZ_SCRATCH"); dir && *dir) return dir;
    if (::access("/dev/shm", W_OK | X_OK) == 0) return "/dev/shm";
    if (const char* dir = std::getenv("TMPDIR"); dir && *dir) return dir;
    return "/tmp";
}

}  // namespace ctr_fuzz
