// Where a URDF's <link> and <joint> elements sit in the text: their line, column and
// document order. urdfdom keeps neither, so diagnostics and the order of children in a
// HandModel come from this light scan of the same text. Private to control/.
#pragma once

#include <string>
#include <vector>

namespace dexphase::control::detail {

struct UrdfElementLoc {
  std::string name;
  int line = 0;  // 1-based
  int col = 0;   // 1-based
  int order = 0; // position among the elements of its kind, document order
};

class UrdfTextIndex {
 public:
  // Scan `text` for the <link> and <joint> elements that are direct children of the root
  // element (<robot>). Comments, CDATA and processing instructions are skipped. Never
  // throws on malformed text: it indexes what it can (urdfdom reports the errors).
  explicit UrdfTextIndex(const std::string& text);

  // nullptr when the element was not found.
  const UrdfElementLoc* link(const std::string& name) const { return find(links_, name); }
  const UrdfElementLoc* joint(const std::string& name) const { return find(joints_, name); }

 private:
  static const UrdfElementLoc* find(const std::vector<UrdfElementLoc>& v, const std::string& name);

  std::vector<UrdfElementLoc> links_;
  std::vector<UrdfElementLoc> joints_;
};

}  // namespace dexphase::control::detail
