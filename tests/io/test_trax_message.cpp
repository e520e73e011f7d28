// The TraX message layer (tracker/io/trax_message.h) against the protocol's rules: prefix,
// quoting and escapes, named properties and what is not one, regions, image arguments, and
// base64 against RFC 4648's test vectors.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include "tracker/io/trax_message.h"

using namespace exot::trax;

namespace {
Message parsed(const std::string& line) {
    Message m;
    REQUIRE(parse_message(line, &m));
    return m;
}
}  // namespace

TEST_CASE("lines without the prefix are not messages; names ignore case") {
    Message m;
    CHECK_FALSE(parse_message("hello", &m));
    CHECK_FALSE(parse_message(" @@TRAX:hello", &m));
    CHECK(parsed("@@TRAX:HELLO").type == MessageType::Hello);
    CHECK(parsed("@@TRAX:quit\r").type == MessageType::Quit);
    CHECK(parsed("@@TRAX:frame x").type == MessageType::Frame);
    CHECK_THROWS_AS(parse_message("@@TRAX:hullo", &m), ProtocolError);
    CHECK_THROWS_AS(parse_message("@@TRAX:quit!", &m), ProtocolError);
}

TEST_CASE("arguments: bare and quoted, escapes, properties and look-alikes") {
    const Message m = parsed(R"(@@TRAX:initialize "file:///a b/\"q\"\\x.png" 1,2,3,4 "trax.x=v w" k_1=\n "bad key=1" a+b== =v ab==)");
    REQUIRE(m.arguments.size() == 5);
    CHECK(m.arguments[0] == "file:///a b/\"q\"\\x.png");
    CHECK(m.arguments[1] == "1,2,3,4");
    CHECK(m.arguments[2] == "bad key=1");  // a space is not allowed in a key
    CHECK(m.arguments[3] == "a+b==");      // base64 with padding: '+' cannot be in a key
    CHECK(m.arguments[4] == "=v");         // an empty key
    REQUIRE(m.properties.size() == 3);
    CHECK(m.property("ab") == "=");        // ... but a valid key before '=' makes a property
    CHECK(m.property("trax.x") == "v w");
    CHECK(m.property("k_1") == "\n");
    CHECK(m.property("none", "def") == "def");
}

TEST_CASE("a message as libtrax writes it: everything quoted, a space after the last argument") {
    const Message m = parsed(R"(@@TRAX:initialize "file:///d/00000001.jpg" "10.0000,20.5000,30.0000,40.0000" "trax.version=3" )");
    CHECK(m.type == MessageType::Initialize);
    REQUIRE(m.arguments.size() == 2);
    CHECK(parse_rectangle(m.arguments[1]) == std::array<double, 4>{10, 20.5, 30, 40});
    CHECK(m.property("trax.version") == "3");
}

TEST_CASE("a 64-character key is a property, 65 is not") {
    const std::string k64(64, 'k');
    CHECK(parsed("@@TRAX:state a " + k64 + "=1").property(k64) == "1");
    CHECK(parsed("@@TRAX:state a " + k64 + "k=1").arguments.size() == 2);
}

TEST_CASE("malformed arguments throw") {
    Message m;
    CHECK_THROWS_AS(parse_message(R"(@@TRAX:frame "abc)", &m), ProtocolError);
    CHECK_THROWS_AS(parse_message(R"(@@TRAX:frame "abc"def)", &m), ProtocolError);
    CHECK_THROWS_AS(parse_message(R"(@@TRAX:frame abc\)", &m), ProtocolError);
    CHECK_THROWS_AS(parse_message(R"(@@TRAX:frame ab"c)", &m), ProtocolError);
}

TEST_CASE("format then parse gives the message back") {
    Message m;
    m.type = MessageType::State;
    m.arguments = {"1,2,3,4", "a \"b\" \\ c\nd", ""};
    m.properties = {{"confidence", "0.5"}, {"x.y", "new\nline \"q\""}};
    const std::string line = format_message(m);
    CHECK(line.back() == '\n');
    CHECK(line.find('\n') == line.size() - 1);
    const Message back = parsed(line.substr(0, line.size() - 1));
    CHECK(back.type == MessageType::State);
    CHECK(back.arguments == m.arguments);
    CHECK(back.properties == m.properties);
    m.properties.push_back({"bad key", "1"});
    CHECK_THROWS_AS(format_message(m), std::invalid_argument);
}

TEST_CASE("rectangles") {
    const auto r = parse_rectangle("1.5,-2,30, 40");
    CHECK(r[0] == 1.5);
    CHECK(r[1] == -2);
    CHECK(r[3] == 40);
    CHECK(parse_rectangle(format_rectangle({0.1, 1.0 / 3, 1e-7, 12345.678})) ==
          std::array<double, 4>{0.1, 1.0 / 3, 1e-7, 12345.678});
    for (const char* bad : {"1,2,3", "1,2,3,4,5,6", "1,2,,4", "1,2,nan,4", "1,2,inf,4", "mask:1,2,3,4,5", "0"})
        CHECK_THROWS_AS(parse_rectangle(bad), ProtocolError);
}

TEST_CASE("image arguments") {
    using Kind = ImageArgument::Kind;
    CHECK(parse_image_argument("file:///x/y.png").path == "/x/y.png");
    CHECK(parse_image_argument("file:rel.png").path == "rel.png");
    CHECK(parse_image_argument("/abs/C:x.png").kind == Kind::Path);
    CHECK(parse_image_argument("/abs/C:x.png").path == "/abs/C:x.png");
    CHECK(parse_image_argument("http://h/a.png").kind == Kind::Url);
    const ImageArgument mem = parse_image_argument("image:2;1;rgb;AQIDBAUG");
    CHECK(mem.kind == Kind::Memory);
    CHECK(mem.width == 2);
    CHECK(mem.height == 1);
    CHECK(mem.bytes == std::vector<uint8_t>{1, 2, 3, 4, 5, 6});
    CHECK(parse_image_argument("image:1;1;gray16;AQI=").bytes.size() == 2);
    const ImageArgument d1 = parse_image_argument("data:image/png;iVBORw==");
    const ImageArgument d2 = parse_image_argument("data:image/png;base64,iVBORw==");
    CHECK(d1.kind == Kind::Data);
    CHECK(d1.bytes == d2.bytes);
    CHECK(d1.bytes == std::vector<uint8_t>{0x89, 'P', 'N', 'G'});
    for (const char* bad : {"", "file://", "image:2;1;rgb;AQID", "image:0;1;rgb;", "image:2;1;bgr;AQIDBAUG", "image:2;1;rgb",
                            "image:1.5;1;gray8;AQ==", "data:image/gif;R0lG", "data:image/png;", "data:image/png;a*b="})
        CHECK_THROWS_AS(parse_image_argument(bad), ProtocolError);
}

TEST_CASE("base64: RFC 4648 test vectors both ways, bad input refused") {
    const char* plain[] = {"", "f", "fo", "foo", "foob", "fooba", "foobar"};
    const char* coded[] = {"", "Zg==", "Zm8=", "Zm9v", "Zm9vYg==", "Zm9vYmE=", "Zm9vYmFy"};
    for (int i = 0; i < 7; ++i) {
        const std::string p = plain[i];
        CHECK(base64_encode(reinterpret_cast<const uint8_t*>(p.data()), p.size()) == coded[i]);
        const std::vector<uint8_t> d = base64_decode(coded[i]);
        CHECK(std::string(d.begin(), d.end()) == p);
    }
    CHECK(base64_decode("Zm8").size() == 2);  // padding optional
    for (const char* bad : {"Z", "Zm9vY", "Zg=a", "Zg===", "Z m9v", "Zm9v\n"}) CHECK_THROWS_AS(base64_decode(bad), ProtocolError);
}
