// The TraX protocol's messages (version 3, votchallenge/trax docs/protocol.rst), as plain text:
// parsing a received line into a message and formatting a message into a line, the region
// and image arguments, and base64. No tracker, no I/O: the session (tracker/cli/cmd_trax.cpp)
// and the stream (tracker/io/trax_stream.h) use it.
//
// A message is one line: the prefix "@@TRAX:", the message name, then space-separated
// arguments. An argument is either bare or enclosed in double quotes; inside it "\n" stands
// for a newline and a backslash makes the next character literal ("\"", "\\"). An argument of
// the form key=value whose key has only letters, digits, '.' and '_' (at most 64 of them) is
// a named property; any other argument is positional (so "image:W;H;rgb;...==" stays one).
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace exot {
namespace trax {

// A received line that violates the protocol; the session ends on it.
class ProtocolError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

enum class MessageType { Hello, Initialize, Frame, State, Quit };
const char* message_name(MessageType t);

struct Message {
    MessageType type = MessageType::Quit;
    std::vector<std::string> arguments;                         // positional, in order
    std::vector<std::pair<std::string, std::string>> properties;  // named, in order
    // The value of property `key`, or `def` when absent (the last one wins when repeated).
    std::string property(const std::string& key, const std::string& def = "") const;
};

constexpr const char* kPrefix = "@@TRAX:";

// True for a key the protocol allows: 1-64 of [A-Za-z0-9._].
bool valid_key(const std::string& key);

// One received line (without its newline; a trailing '\r' is dropped). Returns false for a
// line without the "@@TRAX:" prefix, which the protocol lets a party ignore. Throws
// ProtocolError for an unknown message name (names are compared ignoring case), an
// unterminated quote, a dangling backslash or text glued to a closing quote.
bool parse_message(const std::string& line, Message* out);

// The line for `m`, newline included: every argument and property quoted and escaped.
// Throws std::invalid_argument for a property key valid_key() refuses.
std::string format_message(const Message& m);

// "x,y,w,h" (the protocol's rectangle region: left, top, width, height). Throws ProtocolError
// for anything but four finite numbers: a polygon, a mask ("mask:..."), a special code.
std::array<double, 4> parse_rectangle(const std::string& s);
// The rectangle with each number printed round-trip exact (%.17g), as results.tsv has it.
std::string format_rectangle(const std::array<double, 4>& r);

// An image argument. "file://PATH", "file:PATH" or a bare path (the legacy form) -> Path;
// "image:W;H;FORMAT;BASE64" (raw rows, FORMAT rgb, gray8 or gray16) -> Memory;
// "data:MIME;BASE64" (libtrax's form) or "data:MIME;base64,BASE64" (RFC 2397) with an
// encoded JPEG or PNG -> Data; any other "scheme:" -> Url (not supported by the server).
struct ImageArgument {
    enum class Kind { Path, Memory, Data, Url } kind = Kind::Path;
    std::string path;            // Path: the file; Url: the whole argument
    int width = 0, height = 0;   // Memory
    std::string format;          // Memory: rgb | gray8 | gray16; Data: the MIME type
    std::vector<uint8_t> bytes;  // Memory: the rows; Data: the encoded file
};
// Throws ProtocolError for a malformed memory or data argument (bad header, bad base64, a
// byte count that does not match W x H x FORMAT).
ImageArgument parse_image_argument(const std::string& s);

// Standard base64 (RFC 4648, '+' '/', '=' padding optional). Throws ProtocolError for any
// other character or a truncated group.
std::vector<uint8_t> base64_decode(const std::string& s);
std::string base64_encode(const uint8_t* data, size_t size);

}  // namespace trax
}  // namespace exot
