// Where a URDF's <link> and <joint> elements sit in the text: their line, column and
// document order, and the elements nested in them (<mass>, <limit>, a collision's
// <sphere>) with their attributes as written. urdfdom keeps none of this, and drops a
// value it cannot read without saying where, so diagnostics and the order of children in
// a HandModel come from this light scan of the same text. Private to control/.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace dexphase::control::detail {

// An element inside a <link> or <joint>.
struct UrdfInnerElement {
  std::string path;  // tags from the link or joint down, e.g. "collision/geometry/sphere"
  std::string body;  // the start tag's attributes, as written
  int line = 0;      // 1-based
  int col = 0;       // 1-based

  // the value of attribute `key`; false when absent
  bool attribute(const std::string& key, std::string& value) const;
};

struct UrdfElementLoc {
  std::string name;
  int line = 0;  // 1-based
  int col = 0;   // 1-based
  int order = 0; // position among the elements of its kind, document order
  std::vector<UrdfInnerElement> inner;  // document order

  // the inner elements at `path`, document order
  std::vector<const UrdfInnerElement*> find(const std::string& path) const;
};

class UrdfTextIndex {
 public:
  // Scan `text` for the <link> and <joint> elements that are direct children of the root
  // element (<robot>). Comments, CDATA and processing instructions are skipped. Never
  // throws on malformed text: it indexes what it can (urdfdom reports the errors).
  explicit UrdfTextIndex(const std::string& text);

  // nullptr when the element was not found.
  const UrdfElementLoc* link(const std::string& name) const { return find(links_, link_of_, name); }
  const UrdfElementLoc* joint(const std::string& name) const { return find(joints_, joint_of_, name); }
  // every <joint>, document order
  const std::vector<UrdfElementLoc>& joints() const { return joints_; }

  // the deepest nesting of elements (the root element is at depth 1)
  int max_depth() const { return max_depth_; }
  // where the first start tag at `depth` (1 to 1024) sits; line 0 when none is that deep
  std::pair<int, int> first_at_depth(int depth) const {
    return depth >= 1 && depth <= static_cast<int>(first_at_depth_.size()) ? first_at_depth_[depth - 1]
                                                                           : std::pair<int, int>{0, 0};
  }
  // start tags in the whole text
  std::size_t elements() const { return elements_; }

 private:
  static const UrdfElementLoc* find(const std::vector<UrdfElementLoc>& v, const std::map<std::string, std::size_t>& of,
                                    const std::string& name);

  std::vector<UrdfElementLoc> links_;
  std::vector<UrdfElementLoc> joints_;
  std::map<std::string, std::size_t> link_of_, joint_of_;  // name -> index
  int max_depth_ = 0;
  std::vector<std::pair<int, int>> first_at_depth_;  // line and column
  std::size_t elements_ = 0;
};

}  // namespace dexphase::control::detail
