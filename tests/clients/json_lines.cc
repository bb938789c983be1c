#include "tests/clients/json_lines.h"

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <sstream>

namespace placerec::testing {
namespace {

const google::protobuf::Value* Field(const Struct& object, const std::string& key,
                                     google::protobuf::Value::KindCase kind) {
  const auto it = object.fields().find(key);
  if (it == object.fields().end()) {
    ADD_FAILURE() << "no key \"" << key << "\" in the JSON object";
    return nullptr;
  }
  if (it->second.kind_case() != kind) {
    ADD_FAILURE() << "key \"" << key << "\" is of another JSON type";
    return nullptr;
  }
  return &it->second;
}

}  // namespace

std::vector<Struct> JsonLines(const std::string& text) {
  std::vector<Struct> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    Struct object;
    const auto status = google::protobuf::util::JsonStringToMessage(line, &object);
    if (!status.ok()) {
      ADD_FAILURE() << "not a JSON object: " << line;
      continue;
    }
    lines.push_back(std::move(object));
  }
  return lines;
}

Struct JsonObject(const std::string& text) {
  std::vector<Struct> lines = JsonLines(text);
  if (lines.size() != 1) {
    ADD_FAILURE() << "expected one JSON line, got " << lines.size() << ":\n" << text;
    return {};
  }
  return lines.front();
}

double Number(const Struct& object, const std::string& key) {
  const auto* value = Field(object, key, google::protobuf::Value::kNumberValue);
  return value ? value->number_value() : 0.0;
}

std::string Text(const Struct& object, const std::string& key) {
  const auto* value = Field(object, key, google::protobuf::Value::kStringValue);
  return value ? value->string_value() : std::string();
}

bool Flag(const Struct& object, const std::string& key) {
  const auto* value = Field(object, key, google::protobuf::Value::kBoolValue);
  return value ? value->bool_value() : false;
}

const ListValue& List(const Struct& object, const std::string& key) {
  const auto* value = Field(object, key, google::protobuf::Value::kListValue);
  return value ? value->list_value() : ListValue::default_instance();
}

const Struct& Object(const Struct& object, const std::string& key) {
  const auto* value = Field(object, key, google::protobuf::Value::kStructValue);
  return value ? value->struct_value() : Struct::default_instance();
}

}  // namespace placerec::testing
