#include "dexphase/record/task_graph.hpp"

#include <algorithm>
#include <cctype>
#include <map>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

namespace dexphase::record {

using namespace control;  // the framework's types, whose runs this records
namespace {

// dot's keywords may not be bare IDs (dot compares them case-insensitively)
bool is_keyword(const std::string& s) {
  std::string lower = s;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return lower == "node" || lower == "edge" || lower == "graph" || lower == "digraph" ||
         lower == "subgraph" || lower == "strict";
}

bool is_identifier(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  return !is_keyword(s);
}

// the text of a quoted dot string (no surrounding quotes)
std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out;
}

std::string quoted(const std::string& s) { return "\"" + escape(s) + "\""; }

// a dot ID: bare when it can be, quoted otherwise
std::string id(const std::string& s) { return is_identifier(s) ? s : quoted(s); }

std::string cluster_id(const std::string& manager) { return id("cluster_" + manager); }
std::string chain_cluster_id(const std::string& manager, const std::string& chain) {
  return id("cluster_" + manager + "__" + chain);
}

struct Edge {
  std::string tail;
  std::string head;
  std::vector<std::string> attrs;
};

class DotWriter {
 public:
  explicit DotWriter(const TaskSpec& task) : task_(task) {
    for (const PhaseSpec& p : task_.phases) phases_.emplace(p.name, &p);  // first declaration wins
  }

  std::string write() {
    out_ << "digraph task {\n";
    out_ << "  // phase/event diagram (notation of Hyde, Tremblay and Cutkosky 1995, Figure 1)\n";
    out_ << "  compound=true;\n";
    out_ << "  rankdir=LR;\n";
    out_ << "  fontname=\"Helvetica\";\n";
    out_ << "  node [fontname=\"Helvetica\", fontsize=11];\n";
    out_ << "  edge [fontname=\"Helvetica\", fontsize=9];\n";

    // the root manager's box, then every phase that no chain reaches, in declaration order
    const PhaseSpec* root = find(task_.root);
    if (root != nullptr) write_phase(*root, nullptr, 1);
    for (const PhaseSpec& p : task_.phases)
      if (written_.count(p.name) == 0) write_phase(p, nullptr, 1);

    // outcomes reached from outside any chain, and exits to phases nobody declared
    std::vector<std::string> loose_outcomes;
    for (const PhaseSpec& p : task_.phases)
      if (chain_of_.count(p.name) == 0) collect_outcomes(p, loose_outcomes);
    for (const std::string& o : loose_outcomes) write_outcome(o, outcome_id(nullptr, nullptr, o), 1);
    for (const PhaseSpec& p : task_.phases)
      for (const ExitSpec& e : p.exits)
        for (const TargetSpec* t : {&e.to, &e.exhausted})
          if (t->kind == TargetSpec::Kind::kPhase && find(t->name) == nullptr &&
              written_.count(t->name) == 0)
            write_unknown(t->name, 1);

    // arcs last, so that every node already sits in its box
    for (const PhaseSpec& p : task_.phases)
      if (written_.count(p.name) != 0) add_exit_edges(p);
    out_ << "  // layout only: boxes' anchors before and after their contents\n";
    for (const Edge& e : layout_) write_edge(e);
    out_ << "  // events\n";
    for (const Edge& e : edges_) write_edge(e);
    out_ << "}\n";
    return out_.str();
  }

 private:
  void write_edge(const Edge& e) {
    out_ << "  " << e.tail << " -> " << e.head;
    if (!e.attrs.empty()) {
      out_ << " [";
      for (std::size_t i = 0; i < e.attrs.size(); ++i) out_ << (i ? ", " : "") << e.attrs[i];
      out_ << "]";
    }
    out_ << ";\n";
  }

  struct Place {
    const PhaseSpec* manager;
    const ChainSpec* chain;
  };

  const PhaseSpec* find(const std::string& name) const {
    auto it = phases_.find(name);
    return it == phases_.end() ? nullptr : it->second;
  }

  static std::string indent(int depth) { return std::string(static_cast<std::size_t>(depth) * 2, ' '); }

  static std::string outcome_id(const PhaseSpec* manager, const ChainSpec* chain, const std::string& o) {
    if (manager == nullptr || chain == nullptr) return id("outcome__" + o);
    return id(manager->name + "__" + chain->name + "__outcome__" + o);
  }

  // a phase as a node (action) or a box (manager) inside the chain `place`
  void write_phase(const PhaseSpec& p, const Place* place, int depth) {
    written_.insert(p.name);
    if (place != nullptr) chain_of_[p.name] = *place;
    if (p.type == PhaseType::kManager) {
      write_manager(p, depth);
      return;
    }
    const std::string in = indent(depth);
    const bool terminal = !p.outcome.empty();
    out_ << in << id(p.name) << " [shape=" << (terminal ? "doublecircle" : "circle") << ", label=\""
         << escape(p.name);
    if (terminal) out_ << "\\n(" << escape(p.outcome) << ")";
    out_ << "\"";
    const std::string tip = tooltip(p);
    if (!tip.empty()) out_ << ", tooltip=" << quoted(tip);
    out_ << "];\n";
  }

  // the anchors carry the box's arcs: `M` (first rank) takes the arcs in, `M__out` (after
  // every sink of the sub-chains, by invisible arcs) sends the manager's exits out
  static std::string in_anchor(const PhaseSpec& m) { return id(m.name); }
  static std::string out_anchor(const PhaseSpec& m) { return id(m.name + "__out"); }

  void write_manager(const PhaseSpec& m, int depth) {
    const std::string in = indent(depth);
    out_ << in << "subgraph " << cluster_id(m.name) << " {\n";
    out_ << in << "  label=\"" << escape(m.name);
    if (!m.outcome.empty()) out_ << " (" << escape(m.outcome) << ")";
    out_ << "\";\n";
    out_ << in << "  style=solid; penwidth=1.5; labeljust=l;\n";
    const std::string tip = tooltip(m);
    if (!tip.empty()) out_ << in << "  tooltip=" << quoted(tip) << ";\n";
    const char* anchor = " [shape=point, style=invis, width=0, height=0, label=\"\"];\n";
    out_ << in << "  " << in_anchor(m) << anchor;
    out_ << in << "  " << out_anchor(m) << anchor;
    for (const ChainSpec& c : m.chains) write_chain(m, c, depth + 1);
    out_ << in << "}\n";
  }

  void write_chain(const PhaseSpec& m, const ChainSpec& c, int depth) {
    const std::string in = indent(depth);
    out_ << in << "subgraph " << chain_cluster_id(m.name, c.name) << " {\n";
    out_ << in << "  label=" << quoted(c.name) << ";\n";
    out_ << in << "  style=dashed; penwidth=1; labeljust=l;\n";
    const Place place{&m, &c};

    // the entry marker: an arc from nowhere into the chain's first phase
    const std::string entry_id = id(m.name + "__" + c.name + "__entry");
    out_ << in << "  " << entry_id << " [shape=point, width=0.08, label=\"\"];\n";
    layout_.push_back({in_anchor(m), entry_id, {"style=invis"}});

    std::vector<const PhaseSpec*> members;
    for (const std::string& name : c.phases) {
      if (written_.count(name) != 0) continue;
      const PhaseSpec* p = find(name);
      if (p == nullptr) {
        write_unknown(name, depth + 1);
        continue;
      }
      write_phase(*p, &place, depth + 1);
      members.push_back(p);
    }
    if (!c.entry.empty()) {
      const PhaseSpec* e = find(c.entry);
      if (e == nullptr && written_.count(c.entry) == 0) write_unknown(c.entry, depth + 1);
      Edge edge{entry_id, id(c.entry), {}};
      if (e != nullptr && e->type == PhaseType::kManager) edge.attrs.push_back("lhead=" + cluster_id(e->name));
      edges_.push_back(std::move(edge));
    }

    // the outcomes this chain's phases exit to
    std::vector<std::string> outcomes;
    for (const PhaseSpec* p : members) collect_outcomes(*p, outcomes);
    for (const std::string& o : outcomes) write_outcome(o, outcome_id(&m, &c, o), depth + 1);
    out_ << in << "}\n";

    // the sinks of the chain (no arc to another phase) come before the manager's exits
    for (const PhaseSpec* p : members) {
      const bool sink = std::none_of(p->exits.begin(), p->exits.end(), [](const ExitSpec& e) {
        return e.to.kind == TargetSpec::Kind::kPhase || e.exhausted.kind == TargetSpec::Kind::kPhase;
      });
      if (sink) layout_.push_back({p->type == PhaseType::kManager ? out_anchor(*p) : id(p->name), out_anchor(m),
                                   {"style=invis"}});
    }
    for (const std::string& o : outcomes) layout_.push_back({outcome_id(&m, &c, o), out_anchor(m), {"style=invis"}});
  }

  static void collect_outcomes(const PhaseSpec& p, std::vector<std::string>& outcomes) {
    for (const ExitSpec& e : p.exits)
      for (const TargetSpec* t : {&e.to, &e.exhausted})
        if (t->kind == TargetSpec::Kind::kOutcome &&
            std::find(outcomes.begin(), outcomes.end(), t->name) == outcomes.end())
          outcomes.push_back(t->name);
  }

  void write_outcome(const std::string& outcome, const std::string& node, int depth) {
    out_ << indent(depth) << node << " [shape=plaintext, fontsize=9, width=0, height=0, label="
         << quoted(outcome) << "];\n";
  }

  void write_unknown(const std::string& name, int depth) {
    written_.insert(name);
    out_ << indent(depth) << id(name) << " [shape=circle, style=dashed, label=\"" << escape(name)
         << "\\n(unknown)\"];\n";
  }

  static std::string tooltip(const PhaseSpec& p) {
    std::string tip = p.description;
    if (!p.fingers.empty()) {
      if (!tip.empty()) tip += "\n";
      tip += "fingers:";
      for (const std::string& f : p.fingers) tip += " " + f;
    }
    return tip;
  }

  // whether phase `name` is drawn inside manager `manager` (at any depth)
  bool inside(const std::string& name, const std::string& manager) const {
    std::set<std::string> seen;
    std::string at = name;
    while (seen.insert(at).second) {
      auto it = chain_of_.find(at);
      if (it == chain_of_.end()) return false;
      at = it->second.manager->name;
      if (at == manager) return true;
    }
    return false;
  }

  void add_exit_edges(const PhaseSpec& p) {
    auto place = chain_of_.find(p.name);
    const PhaseSpec* manager = place == chain_of_.end() ? nullptr : place->second.manager;
    const ChainSpec* chain = place == chain_of_.end() ? nullptr : place->second.chain;
    for (const ExitSpec& e : p.exits) {
      std::string label = e.event;
      if (e.retries >= 0) label += " (x " + std::to_string(e.retries) + ")";
      add_edge(p, e.to, manager, chain, label, false);
      if (e.retries >= 0) add_edge(p, e.exhausted, manager, chain, e.event + " (exhausted)", true);
    }
  }

  void add_edge(const PhaseSpec& from, const TargetSpec& to, const PhaseSpec* manager, const ChainSpec* chain,
                const std::string& label, bool dashed) {
    if (to.kind == TargetSpec::Kind::kNone) return;
    Edge edge{from.type == PhaseType::kManager ? out_anchor(from) : id(from.name), {}, {"label=" + quoted(label)}};
    if (dashed) edge.attrs.push_back("style=dashed");
    if (to.kind == TargetSpec::Kind::kOutcome) {
      edge.head = outcome_id(manager, chain, to.name);
    } else {
      edge.head = id(to.name);
      const PhaseSpec* target = find(to.name);
      // clip at the target's box, unless the arc starts inside it
      if (target != nullptr && target->type == PhaseType::kManager && target->name != from.name &&
          !inside(from.name, target->name))
        edge.attrs.push_back("lhead=" + cluster_id(target->name));
    }
    // leave from the source's box, unless the arc ends inside it
    const bool to_phase = to.kind == TargetSpec::Kind::kPhase;
    if (from.type == PhaseType::kManager && !(to_phase && (to.name == from.name || inside(to.name, from.name))))
      edge.attrs.push_back("ltail=" + cluster_id(from.name));
    edges_.push_back(std::move(edge));
  }

  const TaskSpec& task_;
  std::map<std::string, const PhaseSpec*> phases_;
  std::ostringstream out_;
  std::set<std::string> written_;       // nodes and boxes already drawn
  std::map<std::string, Place> chain_of_;  // the chain each drawn phase sits in
  std::vector<Edge> layout_;  // invisible arcs that order the boxes' anchors
  std::vector<Edge> edges_;   // the chains' arcs
};

}  // namespace

std::string task_to_dot(const TaskSpec& task) { return DotWriter(task).write(); }

}  // namespace dexphase::record
