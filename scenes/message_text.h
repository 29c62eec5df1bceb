#pragma once
/// Input quoted in an error message: file names, OBJ tokens, YAML scalars and keys.
#include <string>
#include <string_view>

namespace rt {

/// `text` with every byte that is not printable valid UTF-8 written as \xHH: control
/// characters (NUL, newline, tab, DEL; C1 controls U+0080..U+009F byte by byte) and every byte
/// of an invalid, overlong or surrogate UTF-8 sequence. Everything else, backslashes included,
/// is unchanged, so escaping twice changes nothing. The result is valid UTF-8 without NUL, safe
/// for a terminal, a C string and Python.
std::string EscapeForMessage(std::string_view text);

}  // namespace rt
