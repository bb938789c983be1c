// A minimal streaming JSON writer for the CLI's --json output.
//
//   JsonWriter json;
//   json.BeginObject().Key("width").Number(768).Key("name").String("x").EndObject();
//   std::cout << json.str() << "\n";
//
// Thread-compatible.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace placerec::cli {

class JsonWriter {
 public:
  JsonWriter& BeginObject();
  JsonWriter& EndObject();
  JsonWriter& BeginArray();
  JsonWriter& EndArray();
  JsonWriter& Key(std::string_view key);
  JsonWriter& String(std::string_view value);
  JsonWriter& Number(double value);
  JsonWriter& Integer(long long value);
  JsonWriter& Bool(bool value);
  const std::string& str() const { return out_; }

 private:
  void BeforeValue();
  void AppendEscaped(std::string_view text);

  std::string out_;
  std::vector<bool> first_in_scope_;  // per open object/array: no element written yet
  bool after_key_ = false;
};

}  // namespace placerec::cli
