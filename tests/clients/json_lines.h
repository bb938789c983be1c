// Reading the CLI's JSON output in tests, through protobuf's JSON parser
// into google.protobuf.Struct (numbers are doubles: exact below 2^53, which
// covers microsecond times).
//
//   std::vector<Struct> lines = JsonLines(result.out);
//   EXPECT_EQ(Number(lines[0], "scene_id"), 1);
//
// A line that does not parse, or a key that is absent or of another type,
// fails the current test (ADD_FAILURE) and reads as 0 / "" / false / empty.
#pragma once

#include <google/protobuf/struct.pb.h>

#include <string>
#include <vector>

namespace placerec::testing {

using google::protobuf::ListValue;
using google::protobuf::Struct;

std::vector<Struct> JsonLines(const std::string& text);
// Exactly one JSON line.
Struct JsonObject(const std::string& text);

double Number(const Struct& object, const std::string& key);
std::string Text(const Struct& object, const std::string& key);
bool Flag(const Struct& object, const std::string& key);
const ListValue& List(const Struct& object, const std::string& key);
const Struct& Object(const Struct& object, const std::string& key);

}  // namespace placerec::testing
