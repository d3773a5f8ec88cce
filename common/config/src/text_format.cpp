// Loading the scenario's Protobuf text format: the parser's errors as problems (at the token at
// fault, an unbalanced brace said to be one, a "did you mean" for a misspelt field or enum value),
// the network override file, and reading the files.
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "parts.hpp"

namespace teleop::config {
namespace detail {
namespace {

namespace gp = google::protobuf;

// Levenshtein distance: insertions, deletions and substitutions of one character each.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// The candidate nearest to `word` by edit distance, when it is near enough to be a typo of it
// (at most a third of the word's letters, at least 2); empty otherwise.
std::string nearest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

// The text between the n-th pair of double quotes of `message` (n = 0, 1, ...), or empty.
std::string quoted_part(const std::string& message, int n) {
  std::size_t a = std::string::npos, b = 0;
  for (int k = 0; k <= n; ++k) {
    a = message.find('"', b);
    if (a == std::string::npos) return "";
    b = message.find('"', a + 1);
    if (b == std::string::npos) return "";
    ++b;
  }
  return message.substr(a + 1, b - a - 2);
}

// "; did you mean "x"?" for the parser's unknown field and unknown enum value errors, from the
// schema's names by edit distance; empty when nothing is near.
std::string did_you_mean(const std::string& message) {
  const gp::Descriptor* scenario = pb::Scenario::descriptor();
  std::vector<std::string> names;
  std::string word;
  if (message.find("has no field named") != std::string::npos) {
    // Message type "teleop.config.pb.Link" has no field named "unifrom".
    const gp::Descriptor* type =
        gp::DescriptorPool::generated_pool()->FindMessageTypeByName(quoted_part(message, 0));
    word = quoted_part(message, 1);
    if (type) {
      for (int k = 0; k < type->field_count(); ++k) names.push_back(type->field(k)->name());
    }
  } else if (message.find("Unknown enumeration value") != std::string::npos) {
    // Unknown enumeration value of "PAKET" for field "channel".
    word = quoted_part(message, 0);
    const std::string field = quoted_part(message, 1);
    const gp::FileDescriptor* file = scenario->file();
    for (int m = 0; m < file->message_type_count(); ++m) {
      const gp::FieldDescriptor* f = file->message_type(m)->FindFieldByName(field);
      if (!f || !f->enum_type()) continue;
      for (int v = 0; v < f->enum_type()->value_count(); ++v)
        names.push_back(f->enum_type()->value(v)->name());
    }
  }
  const std::string best = word.empty() ? "" : nearest(word, names);
  return best.empty() ? "" : "; did you mean \"" + best + "\"?";
}

// One error or warning of the parser, as it reported it (line and column from 0).
struct RawError {
  int line;
  int column;
  std::string message;
};

class Collector : public gp::io::ErrorCollector {
 public:
  void AddError(int line, gp::io::ColumnNumber column, const std::string& message) override {
    errors.push_back({line, column, message});
  }
  void AddWarning(int line, gp::io::ColumnNumber column, const std::string& message) override {
    AddError(line, column, message);
  }
  std::vector<RawError> errors;
};

// The tokenizer's own complaints are the parser's too (it reads with the same tokenizer): ignored.
class Quiet : public gp::io::ErrorCollector {
 public:
  void AddError(int, gp::io::ColumnNumber, const std::string&) override {}
};

struct Token {
  gp::io::Tokenizer::TokenType type;
  std::string text;
  int line;
  int column;
};

bool before(const Token& t, int line, int column) {
  return t.line < line || (t.line == line && t.column < column);
}

// The text's tokens, as TextFormat::Parser's tokenizer sees them: strings are one token each and
// # comments are skipped, so braces inside them do not count.
std::vector<Token> tokenize(const std::string& text) {
  gp::io::ArrayInputStream input(text.data(), static_cast<int>(text.size()));
  Quiet quiet;
  gp::io::Tokenizer tok(&input, &quiet);
  tok.set_comment_style(gp::io::Tokenizer::SH_COMMENT_STYLE);
  tok.set_allow_f_after_float(true);
  tok.set_require_space_after_number(false);
  tok.set_allow_multiline_strings(true);
  std::vector<Token> out;
  while (tok.Next()) {
    const gp::io::Tokenizer::Token& t = tok.current();
    out.push_back({t.type, t.text, t.line, t.column});
  }
  return out;
}

// The parser notices these only after it has consumed the token at fault (the field's name, the
// enum or bool value), and reports them at the next token, which may be on the next line.
bool reported_after_its_token(const std::string& m) {
  for (const char* prefix : {"Message type \"", "Unknown enumeration value of \"",
                             "Invalid value for boolean field \"", "Non-repeated field \""}) {
    if (m.rfind(prefix, 0) == 0) return true;
  }
  return m.rfind("Field \"", 0) == 0 && m.find("\" is specified along with field \"") !=
                                            std::string::npos;  // two members of a oneof
}

// Whether `name` is a field of some message of the schema other than `type`: a field of an
// enclosing block, when the parser looked for it in a block that was not closed.
bool field_elsewhere(const std::string& name, const std::string& type) {
  const gp::FileDescriptor* file = pb::Scenario::descriptor()->file();
  bool found = false;
  std::vector<const gp::Descriptor*> todo;
  for (int m = 0; m < file->message_type_count(); ++m) todo.push_back(file->message_type(m));
  while (!todo.empty()) {
    const gp::Descriptor* d = todo.back();
    todo.pop_back();
    for (int n = 0; n < d->nested_type_count(); ++n) todo.push_back(d->nested_type(n));
    if (d->full_name() != type && d->FindFieldByName(name)) found = true;
  }
  return found;
}

std::string position(int line, int column) {
  return "line " + std::to_string(line + 1) + ":" + std::to_string(column + 1);
}

// "`network {`" for the opening brace tokens[k] (the field's name before it, past a ':'), or "`{`".
std::string opening(const std::vector<Token>& tokens, std::size_t k) {
  std::size_t n = k;
  if (n > 0 && tokens[n - 1].text == ":") --n;
  if (n > 0 && tokens[n - 1].type == gp::io::Tokenizer::TYPE_IDENTIFIER)
    return "`" + tokens[n - 1].text + " {`";
  return "`{`";
}

// When the braces do not balance and the parser's error is one an unbalanced brace causes, the
// problem that says so, in place of the parser's message; empty otherwise.
//  - A `{` never closed: the parser meets a field of an enclosing block inside the unclosed one
//    ("has no field named x", x a field elsewhere in the schema) or the end of the file. Named:
//    the innermost block open where the parser stopped.
//  - A `}` too many: at the top level it closes nothing ("Expected identifier, got: }"); or it
//    closes a block early and the parser meets that block's field in the enclosing one. Named:
//    the `}` closing nothing, or the last `}` before the error and the block it closed.
std::string brace_problem(const std::vector<Token>& tokens, const RawError& e, std::string& where) {
  long depth = 0;
  for (const Token& t : tokens) depth += t.text == "{" ? 1 : t.text == "}" ? -1 : 0;
  if (depth == 0) return "";
  const std::string count = depth > 0 ? std::to_string(depth) + " more `{` than `}`"
                                      : std::to_string(-depth) + " more `}` than `{`";
  // The blocks open where the parser stopped, and the last block closed before it.
  std::vector<std::size_t> open;
  std::size_t k = 0, last_close = tokens.size(), last_closed = tokens.size();
  for (; k < tokens.size() && before(tokens[k], e.line, e.column); ++k) {
    if (tokens[k].text == "{") open.push_back(k);
    if (tokens[k].text == "}") {
      last_close = k;
      last_closed = open.empty() ? tokens.size() : open.back();
      if (!open.empty()) open.pop_back();
    }
  }
  const bool at_end = k == tokens.size();
  const std::string unknown =
      e.message.find("has no field named") != std::string::npos ? quoted_part(e.message, 1) : "";
  const bool misplaced = !unknown.empty() && field_elsewhere(unknown, quoted_part(e.message, 0));
  if (depth > 0 && !open.empty() && (misplaced || at_end)) {
    const Token& b = tokens[open.back()];
    where = position(b.line, b.column);
    return opening(tokens, open.back()) + " is never closed (unbalanced braces: " + count + ")" +
           (at_end ? ": the file ends inside it"
                   : ", so `" + unknown + "` on " + position(e.line, e.column) +
                         " was read as a field of it");
  }
  if (depth < 0 && !at_end && tokens[k].text == "}" && open.empty()) {
    where = position(tokens[k].line, tokens[k].column);
    return "this `}` closes no block (unbalanced braces: " + count + ")";
  }
  if (depth < 0 && misplaced && last_close < tokens.size() && last_closed < tokens.size()) {
    const Token& c = tokens[last_close];
    where = position(c.line, c.column);
    return "this `}` closes " + opening(tokens, last_closed) + " of line " +
           std::to_string(tokens[last_closed].line + 1) + " (unbalanced braces: " + count +
           "), so `" + unknown + "` on " + position(e.line, e.column) + " is outside it";
  }
  return "";
}

// The parser's errors as problems: each at the token it is about, a brace that does not balance
// said so, a "did you mean" for a misspelt name.
void add_parse_errors(const std::string& text, std::vector<RawError> errors, Problems& pr) {
  const std::vector<Token> tokens = tokenize(text);
  bool braces_said = false;
  for (RawError& e : errors) {
    if (reported_after_its_token(e.message)) {
      // The last token before the reported position is the one at fault.
      for (std::size_t k = tokens.size(); k-- > 0;) {
        if (before(tokens[k], e.line, e.column)) {
          e.line = tokens[k].line;
          e.column = tokens[k].column;
          break;
        }
      }
    }
    if (!braces_said) {
      std::string where;
      const std::string braces = brace_problem(tokens, e, where);
      if (!braces.empty()) {
        pr.add(where, "", braces);
        braces_said = true;
        continue;
      }
    }
    const std::string hint = did_you_mean(e.message);
    std::string message = e.message;
    if (!hint.empty() && !message.empty() && message.back() == '.') message.pop_back();
    pr.add(position(e.line, e.column), "", message + hint);
  }
}

}  // namespace

void parse_text(const std::string& text, const std::string& source, pb::Scenario& s,
                const char* hint) {
  Problems pr;
  Collector collector;
  gp::TextFormat::Parser parser;
  parser.RecordErrorsTo(&collector);
  if (!parser.ParseFromString(text, &s)) {
    add_parse_errors(text, collector.errors, pr);
    if (pr.empty()) pr.add("syntax", "", "the file is not valid Protobuf text format");
    if (hint) pr.add("syntax", "", hint);
    pr.throw_if_any(source);
  }
}

void apply_network_override(const NetworkOverride& ov, pb::Scenario& s) {
  pb::Scenario o;
  parse_text(ov.text, ov.source, o,
             "a network override file holds one network { ... } block, written as in a scenario");
  Problems pr;
  std::vector<const gp::FieldDescriptor*> fields;
  o.GetReflection()->ListFields(o, &fields);
  for (const gp::FieldDescriptor* f : fields) {
    if (f->name() != "network") {
      pr.add(f->name(), "", "only a network { ... } block may appear in a network override file");
    }
  }
  if (!o.has_network()) {
    pr.add("network", "", "missing: a network override file holds one network { ... } block");
  }
  pr.throw_if_any(ov.source);
  *s.mutable_network() = o.network();
}

}  // namespace detail

namespace {
std::string read_file(const std::string& path, const char* what) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw ConfigError(path + ": cannot open the " + what + " (" + std::strerror(errno) + ")");
  std::string text;
  char buf[65536];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) text.append(buf, n);
  const bool failed = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  // A directory opens but does not read (EISDIR).
  if (failed)
    throw ConfigError(path + ": cannot read the " + what + " (" + std::strerror(err) + ")");
  return text;
}
}  // namespace

Scenario load_scenario(const std::string& path) {
  return parse_scenario(read_file(path, "scenario file"), path);
}

NetworkOverride load_network_override(const std::string& path) {
  return {read_file(path, "network override file"), path};
}

Scenario load_scenario(const std::string& path, const std::string& network_path) {
  if (network_path.empty()) return load_scenario(path);
  const std::string text = read_file(path, "scenario file");
  return parse_scenario(text, path, load_network_override(network_path));
}

}  // namespace teleop::config
