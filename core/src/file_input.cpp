#include "ctr/file_input.h"

#include <cerrno>
#include <cstdio>
#include <memory>
#include <system_error>

#include <sys/stat.h>

namespace ctr {

namespace {

std::string errnoText(int error) { return std::generic_category().message(error); }

std::string sizeText(std::uint64_t bytes) {
    if (bytes % (1u << 20) == 0) return std::to_string(bytes >> 20) + " MiB";
    return std::to_string(bytes) + " bytes";
}

}  // namespace

InputFileError::InputFileError(const std::string& path, const std::string& reason)
    : std::runtime_error(path + ": " + reason), m_path(path), m_reason(reason) {}

std::uint64_t checkInputFile(const std::string& path, std::uint64_t maxBytes) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) {
        throw InputFileError(path, "cannot open file: " + errnoText(errno));
    }
    const auto mode = st.st_mode & S_IFMT;
    if (mode != S_IFREG) {
        const char* kind = mode == S_IFDIR    ? "a directory"
                           : mode == S_IFIFO  ? "a FIFO (named pipe)"
                           : mode == S_IFCHR  ? "a character device"
                           : mode == S_IFBLK  ? "a block device"
                           : mode == S_IFSOCK ? "a socket"
                                              : "not a regular file";
        throw InputFileError(path, std::string("is ") + kind + ", not a regular file");
    }
    const auto size = static_cast<std::uint64_t>(st.st_size);
    if (size > maxBytes) {
        throw InputFileError(path, std::to_string(size) + " bytes, more than the " +
                                       sizeText(maxBytes) + " limit");
    }
    return size;
}

std::string readInputFile(const std::string& path, std::uint64_t maxBytes) {
    const std::uint64_t size = checkInputFile(path, maxBytes);
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"),
                                                         &std::fclose);
    if (!file) throw InputFileError(path, "cannot open file: " + errnoText(errno));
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
    if (std::ferror(file.get())) throw InputFileError(path, "cannot read file: " + errnoText(errno));
    return text;
}

}  // namespace ctr
