#pragma once
/// Opening files that come from outside (issue 8): every reader of a robot, settings or stream
/// file goes through here first, so that a FIFO, /dev/zero, a directory or a 10 GB "robot" is
/// refused at once with the reason, before a byte is read.

#include <cstdint>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

namespace ctr {

/// A file that cannot be used as input. what() reads "<path>: <reason>".
class InputFileError : public std::runtime_error {
public:
    InputFileError(const std::string& path, const std::string& reason);
    const std::string& path() const { return m_path; }
    const std::string& reason() const { return m_reason; }

private:
    std::string m_path, m_reason;
};

/// Size cap of robot descriptions and settings files, checked before reading.
inline constexpr std::uint64_t kMaxDescriptionBytes = 16u << 20;  // 16 MiB

/// Checks that `path` names a regular file (after symlinks) of at most maxBytes and returns its
/// size. Throws InputFileError naming the reason: missing or unreadable, a directory, a FIFO,
/// a device, a socket, or too large ("17825792 bytes, more than the 16 MiB limit").
std::uint64_t checkInputFile(const std::string& path, std::uint64_t maxBytes = UINT64_MAX);

/// Closes a std::FILE (fclose), for InputFilePtr.
struct FileCloser {
    void operator()(std::FILE* file) const noexcept;
};
using InputFilePtr = std::unique_ptr<std::FILE, FileCloser>;

/// checkInputFile, then opens the file for binary reading and checks the opened file once more
/// (fstat), so that a FIFO or device put in its place between the check and the open is refused
/// as well, and the open itself never waits for a FIFO's writer (it is made non-blocking; reads
/// block as usual). Returns a non-null file; *size (if given) is its size at the open. Throws
/// InputFileError as checkInputFile, or "cannot open file: <errno text>".
InputFilePtr openInputFile(const std::string& path, std::uint64_t maxBytes = UINT64_MAX,
                           std::uint64_t* size = nullptr);

/// openInputFile, then the whole file as text. Throws InputFileError (a read error, or a file
/// that grew past maxBytes while being read).
std::string readInputFile(const std::string& path, std::uint64_t maxBytes = kMaxDescriptionBytes);

}  // namespace ctr
