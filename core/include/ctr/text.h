#pragma once
/// Quoting outside text in messages (issue 8): an error names what is wrong with a short,
/// escaped excerpt of the offending value, never the whole value (a 131 KB cell) and never raw
/// control bytes (a NUL, an escape sequence that would repaint the user's terminal).

#include <cstddef>
#include <string>
#include <string_view>

namespace ctr {

/// Longest excerpt, in input bytes, that messages quote by default.
inline constexpr std::size_t kExcerptBytes = 40;

/// `text` in single quotes, at most maxBytes of it: printable ASCII as is, a backslash as "\\",
/// "\n", "\r", "\t" as such, every other byte (control bytes, DEL, bytes >= 0x80) as "\xNN".
/// A longer text is cut and followed by "... (N bytes)". Never throws except std::bad_alloc.
std::string quoteExcerpt(std::string_view text, std::size_t maxBytes = kExcerptBytes);

}  // namespace ctr
