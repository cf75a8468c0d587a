#include "model/urdf_text_index.hpp"

#include <algorithm>
#include <cctype>
#include <cstddef>

namespace dexphase::control::detail {
namespace {

bool is_space(char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; }

// offset just past `close` at or after `from`, or the end of the text
std::size_t skip_past(const std::string& text, std::size_t from, const char* close) {
  const std::size_t at = text.find(close, from);
  return at == std::string::npos ? text.size() : at + std::char_traits<char>::length(close);
}

// the value of attribute `key` in a start tag's body (between the tag name and '>');
// false when absent
bool find_attribute(const std::string& body, const std::string& key, std::string& value) {
  std::size_t i = 0;
  while (i < body.size()) {
    while (i < body.size() && (is_space(body[i]) || body[i] == '/')) ++i;
    const std::size_t key_begin = i;
    while (i < body.size() && body[i] != '=' && !is_space(body[i]) && body[i] != '/') ++i;
    const std::string k = body.substr(key_begin, i - key_begin);
    while (i < body.size() && is_space(body[i])) ++i;
    if (i >= body.size() || body[i] != '=') {
      if (i == key_begin) ++i;  // stray character: step over it
      continue;
    }
    ++i;
    while (i < body.size() && is_space(body[i])) ++i;
    if (i >= body.size() || (body[i] != '"' && body[i] != '\'')) continue;
    const char quote = body[i++];
    const std::size_t value_begin = i;
    while (i < body.size() && body[i] != quote) ++i;
    if (k == key) {
      value = body.substr(value_begin, i - value_begin);
      return true;
    }
    ++i;
  }
  return false;
}

std::string attribute(const std::string& body, const std::string& key) {
  std::string value;
  find_attribute(body, key, value);
  return value;
}

}  // namespace

UrdfTextIndex::UrdfTextIndex(const std::string& text) {
  // offsets where each line starts, for line and column of an offset
  std::vector<std::size_t> line_starts{0};
  for (std::size_t i = 0; i < text.size(); ++i)
    if (text[i] == '\n') line_starts.push_back(i + 1);
  const auto locate = [&](std::size_t offset, UrdfElementLoc& loc) {
    const auto it = std::upper_bound(line_starts.begin(), line_starts.end(), offset) - 1;
    loc.line = static_cast<int>(it - line_starts.begin()) + 1;
    loc.col = static_cast<int>(offset - *it) + 1;
  };

  // walk the tags, tracking depth below the document root and, inside a link or joint,
  // the tags from it down
  int depth = 0;
  std::vector<UrdfElementLoc>* open = nullptr;  // the list of the link or joint being read
  std::size_t open_index = 0;
  std::vector<std::string> inner_tags;
  std::size_t i = 0;
  while (i < text.size()) {
    if (text[i] != '<') {
      ++i;
      continue;
    }
    if (text.compare(i, 4, "<!--") == 0) {
      i = skip_past(text, i + 4, "-->");
    } else if (text.compare(i, 9, "<![CDATA[") == 0) {
      i = skip_past(text, i + 9, "]]>");
    } else if (text.compare(i, 2, "<?") == 0) {
      i = skip_past(text, i + 2, "?>");
    } else if (text.compare(i, 2, "<!") == 0) {
      i = skip_past(text, i + 2, ">");
    } else if (text.compare(i, 2, "</") == 0) {
      --depth;
      if (open != nullptr) {
        if (inner_tags.empty()) open = nullptr;
        else inner_tags.pop_back();
      }
      i = skip_past(text, i + 2, ">");
    } else {
      // a start tag: its name, then its attributes up to an unquoted '>'
      ++elements_;
      const std::size_t tag_begin = i;
      std::size_t j = i + 1;
      while (j < text.size() && !is_space(text[j]) && text[j] != '/' && text[j] != '>') ++j;
      const std::string tag = text.substr(i + 1, j - i - 1);
      const std::size_t body_begin = j;
      char quote = 0;
      while (j < text.size() && (quote != 0 || text[j] != '>')) {
        if (quote == 0 && (text[j] == '"' || text[j] == '\'')) quote = text[j];
        else if (quote != 0 && text[j] == quote) quote = 0;
        ++j;
      }
      const bool self_closing = j > body_begin && text[j - 1] == '/';
      const std::string body = text.substr(body_begin, j - body_begin);
      if (depth + 1 > max_depth_) {
        max_depth_ = depth + 1;
        if (first_at_depth_.size() < 1024) {
          UrdfElementLoc at;
          locate(tag_begin, at);
          first_at_depth_.emplace_back(at.line, at.col);
        }
      }
      if (depth == 1 && (tag == "link" || tag == "joint")) {
        auto& list = tag == "link" ? links_ : joints_;
        auto& of = tag == "link" ? link_of_ : joint_of_;
        UrdfElementLoc loc;
        loc.name = attribute(body, "name");
        loc.order = static_cast<int>(list.size());
        locate(tag_begin, loc);
        open = nullptr;
        if (of.emplace(loc.name, list.size()).second) {
          list.push_back(loc);
          if (!self_closing) {
            open = &list;
            open_index = list.size() - 1;
          }
        }
        inner_tags.clear();
      } else if (open != nullptr) {
        std::string path;
        for (const auto& t : inner_tags) path += t + "/";
        UrdfInnerElement e{path + tag, body, 0, 0};
        UrdfElementLoc at;
        locate(tag_begin, at);
        e.line = at.line;
        e.col = at.col;
        (*open)[open_index].inner.push_back(std::move(e));
        if (!self_closing) inner_tags.push_back(tag);
      }
      if (!self_closing) ++depth;
      i = j < text.size() ? j + 1 : j;
    }
  }
}

bool UrdfInnerElement::attribute(const std::string& key, std::string& value) const {
  return find_attribute(body, key, value);
}

std::vector<const UrdfInnerElement*> UrdfElementLoc::find(const std::string& path) const {
  std::vector<const UrdfInnerElement*> out;
  for (const auto& e : inner)
    if (e.path == path) out.push_back(&e);
  return out;
}

const UrdfElementLoc* UrdfTextIndex::find(const std::vector<UrdfElementLoc>& v,
                                          const std::map<std::string, std::size_t>& of, const std::string& name) {
  const auto it = of.find(name);
  return it == of.end() ? nullptr : &v[it->second];
}

}  // namespace dexphase::control::detail
