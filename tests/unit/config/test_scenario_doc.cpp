// docs/scenario.md against the schema (common/config/proto/scenario.proto): the page has one
// table row for every field of the scenario, and no row for a field the schema does not have, so
// the reference cannot drift from the schema. Where the schema gives a default, the page's
// default column must start with it.
//
// The schema's fields are walked from the Scenario message's descriptor, recursively: a field of
// message type is a path prefix (`master.aftc.`), a repeated one with `[]` (`operator.torque[].`),
// every other field is a leaf (`master.aftc.k1`). The page's rows are the lines of its tables
// whose first cell is one path in backticks; in it `<side>` stands for master and slave, `<dir>`
// for forward and backward, and `{a,b}` for each of a and b (as in a shell).
#include <google/protobuf/descriptor.h>
#include <gtest/gtest.h>

#include <cctype>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "scenario.pb.h"

namespace {

namespace gp = google::protobuf;

const char* const kPage = TELEOP_SOURCE_DIR "/docs/scenario.md";

// Every leaf path under `m`, with its field.
void walk(const gp::Descriptor* m, const std::string& prefix, int depth,
          std::map<std::string, const gp::FieldDescriptor*>& out) {
  ASSERT_LT(depth, 12) << "the schema nests deeper than 12 levels at " << prefix
                       << " (a recursive message?)";
  for (int i = 0; i < m->field_count(); ++i) {
    const gp::FieldDescriptor* f = m->field(i);
    std::string path = prefix + f->name();
    if (f->type() == gp::FieldDescriptor::TYPE_MESSAGE && f->message_type()->field_count() > 0) {
      if (f->is_repeated()) path += "[]";
      walk(f->message_type(), path + ".", depth + 1, out);
    } else {
      out[path] = f;
    }
  }
}

// `{a,b}` and the two placeholders, expanded.
std::vector<std::string> expand(const std::string& path) {
  for (const auto& [token, values] :
       {std::pair<std::string, std::vector<std::string>>{"<side>", {"master", "slave"}},
        std::pair<std::string, std::vector<std::string>>{"<dir>", {"forward", "backward"}}}) {
    const std::size_t at = path.find(token);
    if (at == std::string::npos) continue;
    std::vector<std::string> out;
    for (const std::string& v : values) {
      for (const std::string& e : expand(path.substr(0, at) + v + path.substr(at + token.size())))
        out.push_back(e);
    }
    return out;
  }
  const std::size_t open = path.find('{');
  if (open == std::string::npos) return {path};
  const std::size_t close = path.find('}', open);
  if (close == std::string::npos) return {path};
  std::vector<std::string> out;
  std::stringstream alternatives(path.substr(open + 1, close - open - 1));
  for (std::string alt; std::getline(alternatives, alt, ',');) {
    for (const std::string& e : expand(path.substr(0, open) + alt + path.substr(close + 1)))
      out.push_back(e);
  }
  return out;
}

struct Row {
  int line = 0;
  std::string path;      // as written
  std::string default_;  // the third cell
};

std::vector<std::string> cells(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream in(line.substr(1));
  for (std::string c; std::getline(in, c, '|');) {
    const std::size_t b = c.find_first_not_of(' ');
    const std::size_t e = c.find_last_not_of(' ');
    out.push_back(b == std::string::npos ? "" : c.substr(b, e - b + 1));
  }
  return out;
}

// The rows of the page's tables whose first cell is one path in backticks.
std::vector<Row> page_rows() {
  std::ifstream in(kPage);
  EXPECT_TRUE(in) << kPage << ": cannot open";
  std::vector<Row> rows;
  int n = 0;
  for (std::string line; std::getline(in, line);) {
    ++n;
    if (line.rfind("| `", 0) != 0) continue;
    const std::vector<std::string> c = cells(line);
    if (c.size() < 3 || c[0].size() < 3 || c[0].back() != '`') continue;
    const std::string path = c[0].substr(1, c[0].size() - 2);
    if (path.find('`') != std::string::npos || path.find(' ') != std::string::npos) continue;
    rows.push_back({n, path, c[2]});
  }
  return rows;
}

std::map<std::string, const gp::FieldDescriptor*> schema() {
  std::map<std::string, const gp::FieldDescriptor*> out;
  walk(teleop::config::pb::Scenario::descriptor(), "", 0, out);
  return out;
}

// The schema's default as the page should begin it: a number, an enum value's name, true/false.
std::string proto_default(const gp::FieldDescriptor* f) {
  switch (f->cpp_type()) {
    case gp::FieldDescriptor::CPPTYPE_DOUBLE: {
      std::ostringstream s;
      s << f->default_value_double();
      return s.str();
    }
    case gp::FieldDescriptor::CPPTYPE_INT32:
      return std::to_string(f->default_value_int32());
    case gp::FieldDescriptor::CPPTYPE_UINT32:
      return std::to_string(f->default_value_uint32());
    case gp::FieldDescriptor::CPPTYPE_UINT64:
      return std::to_string(f->default_value_uint64());
    case gp::FieldDescriptor::CPPTYPE_BOOL:
      return f->default_value_bool() ? "true" : "false";
    case gp::FieldDescriptor::CPPTYPE_ENUM:
      return f->default_value_enum()->name();
    case gp::FieldDescriptor::CPPTYPE_STRING:
      return f->default_value_string();
    default:
      return "";
  }
}

// The page's default cell begins with the schema's default (numbers compared as numbers, so
// `1e-3` is `0.001`; backticks ignored).
bool default_matches(const gp::FieldDescriptor* f, std::string cell) {
  std::string text;
  for (char ch : cell)
    if (ch != '`') text += ch;
  const std::string want = proto_default(f);
  if (f->cpp_type() == gp::FieldDescriptor::CPPTYPE_DOUBLE ||
      f->cpp_type() == gp::FieldDescriptor::CPPTYPE_INT32 ||
      f->cpp_type() == gp::FieldDescriptor::CPPTYPE_UINT32 ||
      f->cpp_type() == gp::FieldDescriptor::CPPTYPE_UINT64) {
    const char* begin = text.c_str();
    char* end = nullptr;
    const double v = std::strtod(begin, &end);
    if (end == begin) return false;
    switch (f->cpp_type()) {
      case gp::FieldDescriptor::CPPTYPE_DOUBLE:
        return v == f->default_value_double();
      case gp::FieldDescriptor::CPPTYPE_INT32:
        return v == f->default_value_int32();
      case gp::FieldDescriptor::CPPTYPE_UINT32:
        return v == f->default_value_uint32();
      default:
        return v == static_cast<double>(f->default_value_uint64());
    }
  }
  return text.compare(0, want.size(), want) == 0 &&
         (text.size() == want.size() ||
          !std::isalnum(static_cast<unsigned char>(text[want.size()])));
}

// A schema path as the page writes it: master.x and slave.x as <side>.x, network.forward.x and
// network.backward.x as network.<dir>.x.
std::string folded(const std::string& path) {
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"master.", "<side>."},
                                 {"slave.", "<side>."},
                                 {"network.forward.", "network.<dir>."},
                                 {"network.backward.", "network.<dir>."}}) {
    if (path.rfind(from, 0) == 0) return to + path.substr(from.size());
  }
  return path;
}

TEST(ScenarioDoc, EveryFieldOfTheSchemaHasARow) {
  const auto fields = schema();
  ASSERT_GT(fields.size(), 100u) << "the walk of the Scenario message found too few fields";
  std::set<std::string> documented;
  for (const Row& r : page_rows())
    for (const std::string& p : expand(r.path)) documented.insert(p);
  std::map<std::string, std::vector<std::string>> missing;  // folded path -> schema paths
  for (const auto& [path, field] : fields)
    if (!documented.count(path)) missing[folded(path)].push_back(path);
  for (const auto& [row, paths] : missing) {
    std::string list;
    for (const std::string& p : paths) list += (list.empty() ? "" : ", ") + p;
    ADD_FAILURE() << "docs/scenario.md has no row for `" << row << "` (" << list << ": field "
                  << fields.at(paths.front())->full_name()
                  << " of common/config/proto/scenario.proto); add a table row\n  | `" << row
                  << "` | unit | default | range | what, where |";
  }
  std::size_t n = 0;
  for (const auto& [row, paths] : missing) n += paths.size();
  EXPECT_EQ(n, 0u) << "of the schema's " << fields.size() << " field paths, " << n
                   << " have no row in docs/scenario.md";
}

TEST(ScenarioDoc, EveryRowIsAFieldOfTheSchema) {
  const auto fields = schema();
  std::map<std::string, int> seen;  // expanded path -> the line that documents it
  for (const Row& r : page_rows()) {
    for (const std::string& p : expand(r.path)) {
      if (!fields.count(p)) {
        ADD_FAILURE() << "docs/scenario.md:" << r.line << ": `" << r.path << "` names `" << p
                      << "`, which is not a field of the schema "
                         "(common/config/proto/scenario.proto)";
      }
      const auto [it, fresh] = seen.emplace(p, r.line);
      if (!fresh) {
        ADD_FAILURE() << "docs/scenario.md:" << r.line << ": `" << p
                      << "` already has a row, on line " << it->second;
      }
    }
  }
}

TEST(ScenarioDoc, DefaultsAreTheSchemas) {
  const auto fields = schema();
  for (const Row& r : page_rows()) {
    for (const std::string& p : expand(r.path)) {
      const auto f = fields.find(p);
      if (f == fields.end() || !f->second->has_default_value()) continue;
      if (!default_matches(f->second, r.default_))
        ADD_FAILURE() << "docs/scenario.md:" << r.line << ": `" << p << "` has the default '"
                      << r.default_ << "'; the schema's is " << proto_default(f->second);
    }
  }
}

TEST(ScenarioDoc, ExpansionOfThePlaceholders) {
  EXPECT_EQ(expand("<side>.aftc.k1"),
            (std::vector<std::string>{"master.aftc.k1", "slave.aftc.k1"}));
  EXPECT_EQ(expand("network.<dir>.loss.{bernoulli,gilbert_elliott.loss_bad}").size(), 4u);
  EXPECT_EQ(expand("dof"), std::vector<std::string>{"dof"});
}

}  // namespace
