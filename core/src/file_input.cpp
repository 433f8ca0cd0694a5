#include "ctr/file_input.h"

#include <cerrno>
#include <cstdio>
#include <memory>
#include <system_error>

#include <sys/stat.h>
#ifndef _WIN32
#include <fcntl.h>
#include <unistd.h>
#endif

namespace ctr {

namespace {

std::string errnoText(int error) {
    return std::generic_category().message(error);
}

std::string sizeText(std::uint64_t bytes) {
    if (bytes % (1u << 20) == 0) return std::to_string(bytes >> 20) + " MiB";
    return std::to_string(bytes) + " bytes";
}

/// The rules of checkInputFile on a stat result (of the path, or of the opened file).
std::uint64_t checkStat(const std::string& path, const struct stat& st, std::uint64_t maxBytes) {
    const auto mode = st.st_mode & S_IFMT;
    if (mode != S_IFREG) {
        const char* kind = mode == S_IFDIR   ? "a directory"
                           : mode == S_IFIFO ? "a FIFO (named pipe)"
                           : mode == S_IFCHR ? "a character device"
#ifdef S_IFBLK
                           : mode == S_IFBLK ? "a block device"
#endif
#ifdef S_IFSOCK
                           : mode == S_IFSOCK ? "a socket"
#endif
                                              : "not a regular file";
        throw InputFileError(path, std::string("is ") + kind + ", not a regular file");
    }
    const auto size = static_cast<std::uint64_t>(st.st_size);
    if (size > maxBytes) {
        throw InputFileError(
            path, std::to_string(size) + " bytes, more than the " + sizeText(maxBytes) + " limit");
    }
    return size;
}

}  // namespace

InputFileError::InputFileError(const std::string& path, const std::string& reason)
    : std::runtime_error(path + ": " + reason), m_path(path), m_reason(reason) {}

void FileCloser::operator()(std::FILE* file) const noexcept {
    if (file) std::fclose(file);
}

std::uint64_t checkInputFile(const std::string& path, std::uint64_t maxBytes) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) {
        throw InputFileError(path, "cannot open file: " + errnoText(errno));
    }
    return checkStat(path, st, maxBytes);
}

InputFilePtr openInputFile(const std::string& path, std::uint64_t maxBytes, std::uint64_t* size) {
    // stat first: a device is refused without being opened (opening one can have effects).
    checkInputFile(path, maxBytes);
#ifdef _WIN32
    InputFilePtr file(std::fopen(path.c_str(), "rb"));
    if (!file) throw InputFileError(path, "cannot open file: " + errnoText(errno));
    struct stat st {};
    if (::fstat(_fileno(file.get()), &st) != 0) {
        throw InputFileError(path, "cannot open file: " + errnoText(errno));
    }
#else
    // O_NONBLOCK: should a FIFO have replaced the file since the stat, the open returns at once
    // instead of waiting for a writer; fstat below then refuses it. O_NOCTTY: a terminal put in
    // its place does not become our controlling terminal.
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) throw InputFileError(path, "cannot open file: " + errnoText(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
        const int error = errno;
        ::close(fd);
        throw InputFileError(path, "cannot open file: " + errnoText(error));
    }
    try {
        checkStat(path, st, maxBytes);
    } catch (...) {
        ::close(fd);
        throw;
    }
    // Regular files never block; clearing the flag keeps reads ordinary on every platform.
    const int flags = ::fcntl(fd, F_GETFL);
    if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
    InputFilePtr file(::fdopen(fd, "rb"));
    if (!file) {
        const int error = errno;
        ::close(fd);
        throw InputFileError(path, "cannot open file: " + errnoText(error));
    }
#endif
    const std::uint64_t bytes = checkStat(path, st, maxBytes);
    if (size) *size = bytes;
    return file;
}

std::string readInputFile(const std::string& path, std::uint64_t maxBytes) {
    std::uint64_t size = 0;
    const InputFilePtr file = openInputFile(path, maxBytes, &size);
    std::string text;
    text.reserve(static_cast<std::size_t>(size));
    char buffer[65536];
    std::size_t n = 0;
    while ((n = std::fread(buffer, 1, sizeof(buffer), file.get())) > 0) {
        if (text.size() + n > maxBytes) {
            throw InputFileError(path, "grew past the " + sizeText(maxBytes) + " limit while read");
        }
        text.append(buffer, n);
    }
    if (std::ferror(file.get()))
        throw InputFileError(path, "cannot read file: " + errnoText(errno));
    return text;
}

}  // namespace ctr
