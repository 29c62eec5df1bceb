// The one file of regiontrack that includes yaml-cpp: YAML text <-> rt::yaml::Node.
#include "scenes/yaml_tree.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdint>
#include <sstream>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "scenes/scene_loader.h"

namespace rt::yaml {
namespace {

Location LocationOf(const YAML::Mark& mark, const std::string& source) {
  // yaml-cpp marks are 0-based, and -1 when the node has no position (an empty document)
  Location where;
  where.source = source;
  if (mark.line >= 0) {
    where.line = mark.line + 1;
    where.column = mark.column + 1;
  }
  return where;
}

/// Where byte `offset` of `text` is: 1-based line, and column in characters (as yaml-cpp).
Location LocationOfOffset(const std::string& text, size_t offset, const std::string& source) {
  Location where{source, 1, 1};
  for (size_t k = 0; k < offset && k < text.size(); ++k) {
    const auto c = static_cast<unsigned char>(text[k]);
    if (c == '\n') {
      ++where.line;
      where.column = 1;
    } else if ((c & 0xC0) != 0x80) {
      ++where.column;
    }
  }
  return where;
}

/// Throws at the first byte of `text` that is not part of a valid UTF-8 sequence (overlong
/// forms, surrogates and code points above U+10FFFF are invalid too).
void CheckUtf8(const std::string& text, const std::string& source) {
  const size_t n = text.size();
  for (size_t k = 0; k < n;) {
    const auto c = static_cast<unsigned char>(text[k]);
    size_t length = 0;
    uint32_t code = 0, min_code = 0;
    if (c < 0x80) {
      ++k;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      length = 2, code = c & 0x1F, min_code = 0x80;
    } else if ((c & 0xF0) == 0xE0) {
      length = 3, code = c & 0x0F, min_code = 0x800;
    } else if ((c & 0xF8) == 0xF0) {
      length = 4, code = c & 0x07, min_code = 0x10000;
    }
    bool valid = length > 0 && k + length <= n;
    for (size_t b = 1; valid && b < length; ++b) {
      const auto next = static_cast<unsigned char>(text[k + b]);
      valid = (next & 0xC0) == 0x80;
      code = (code << 6) | (next & 0x3F);
    }
    valid = valid && code >= min_code && code <= 0x10FFFF && !(code >= 0xD800 && code <= 0xDFFF);
    if (!valid) {
      const Location where = LocationOfOffset(text, k, source);
      throw SceneError(source, where.line, where.column, "",
                       "the text is not valid UTF-8 (byte " + std::to_string(k) +
                           "): scene and study files are UTF-8");
    }
    k += length;
  }
}

size_t CountNodes(const Node& node) {
  size_t count = 1;
  for (const Node& item : node.items) count += CountNodes(item);
  for (const Entry& entry : node.entries) count += CountNodes(entry.value);
  return count;
}

int Height(const Node& node) {
  int height = 0;
  for (const Node& item : node.items) height = std::max(height, Height(item));
  for (const Entry& entry : node.entries) height = std::max(height, Height(entry.value));
  return height + 1;
}

/// Builds a Node tree from yaml-cpp's event stream, never from YAML::Node (whose converters
/// recurse without bound and expand aliases without limit). Nesting is bounded by kMaxDepth,
/// alias expansion by kMaxAliasNodes, and a second document is an error; the builder keeps its
/// own stack, so no input makes it recurse.
class TreeBuilder : public YAML::EventHandler {
 public:
  explicit TreeBuilder(const std::string& source) : source_(source) {}

  Node TakeRoot() { return std::move(root_); }
  bool has_root() const { return has_root_; }

  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents_ > 1) {
      const Location where = LocationOf(mark, source_);
      throw SceneError(source_, where.line, where.column, "",
                       "a second YAML document ('---'): a file holds exactly one document");
    }
  }
  void OnDocumentEnd() override {}

  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    Node node;
    node.where = LocationOf(mark, source_);
    Add(std::move(node), anchor);
  }

  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    const Location where = LocationOf(mark, source_);
    if (open_anchors_.count(anchor))
      throw SceneError(source_, where.line, where.column, Path(),
                       "an alias inside the node it refers to (a recursive alias)");
    const auto it = anchors_.find(anchor);
    if (it == anchors_.end())
      throw SceneError(source_, where.line, where.column, Path(), "an alias to an unknown anchor");
    const Stored& stored = it->second;
    alias_nodes_ += stored.nodes;
    if (alias_nodes_ > kMaxAliasNodes)
      throw SceneError(source_, where.line, where.column, Path(),
                       "aliases expand to more than " + std::to_string(kMaxAliasNodes) +
                           " nodes in total (an alias bomb?)");
    if (static_cast<int>(stack_.size()) + stored.height > kMaxDepth)
      throw SceneError(source_, where.line, where.column, Path(),
                       "nesting deeper than " + std::to_string(kMaxDepth) + " levels");
    Node copy = stored.node;
    copy.where = where;
    Add(std::move(copy), YAML::NullAnchor);
  }

  void OnScalar(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor,
                const std::string& value) override {
    Node node;
    node.kind = Node::Kind::kScalar;
    node.where = LocationOf(mark, source_);
    node.scalar = value;
    // "?" is a plain scalar, "!" a quoted one; !!str is a string; other tags we do not know
    if (tag == "?") {
      node.plain = true;
    } else if (tag == "!" || tag == "tag:yaml.org,2002:str") {
      node.plain = false;
    } else if (!IsKey()) {
      throw SceneError(source_, node.where.line, node.where.column, Path(),
                       "unsupported YAML tag '" + tag + "'");
    }
    Add(std::move(node), anchor);
  }

  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    Open(Node::Kind::kSequence, mark, anchor);
  }
  void OnSequenceEnd() override { Close(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    Open(Node::Kind::kMap, mark, anchor);
  }
  void OnMapEnd() override { Close(); }

 private:
  struct Frame {
    Node node;
    YAML::anchor_t anchor = YAML::NullAnchor;
    bool has_key = false;  // a map frame: the key of the next value has been read
    Entry pending;         // that key
  };
  struct Stored {
    Node node;
    size_t nodes = 0;
    int height = 0;
  };

  bool IsKey() const {
    return !stack_.empty() && stack_.back().node.kind == Node::Kind::kMap && !stack_.back().has_key;
  }

  /// The key path of the node being read.
  std::string Path() const {
    std::string path;
    for (const Frame& frame : stack_) {
      std::string part;
      if (frame.node.kind == Node::Kind::kSequence)
        part = std::to_string(frame.node.items.size());
      else if (frame.has_key)
        part = frame.pending.key;
      else
        break;
      path = path.empty() ? part : path + "." + part;
    }
    return path;
  }

  void Open(Node::Kind kind, const YAML::Mark& mark, YAML::anchor_t anchor) {
    const Location where = LocationOf(mark, source_);
    if (static_cast<int>(stack_.size()) + 1 > kMaxDepth)
      throw SceneError(source_, where.line, where.column, Path(),
                       "nesting deeper than " + std::to_string(kMaxDepth) + " levels");
    if (IsKey())
      throw SceneError(source_, where.line, where.column, Path(), "map keys must be plain strings");
    Frame frame;
    frame.node.kind = kind;
    frame.node.where = where;
    frame.anchor = anchor;
    if (anchor != YAML::NullAnchor) open_anchors_.insert(anchor);
    stack_.push_back(std::move(frame));
  }

  void Close() {
    Frame frame = std::move(stack_.back());
    stack_.pop_back();
    if (frame.anchor != YAML::NullAnchor) open_anchors_.erase(frame.anchor);
    Add(std::move(frame.node), frame.anchor);
  }

  void Add(Node node, YAML::anchor_t anchor) {
    if (anchor != YAML::NullAnchor) {
      // the stored copy counts against the alias budget too (nested anchors copy again)
      Stored stored{node, CountNodes(node), Height(node)};
      alias_nodes_ += stored.nodes;
      if (alias_nodes_ > kMaxAliasNodes)
        throw SceneError(
            source_, node.where.line, node.where.column, Path(),
            "anchors hold more than " + std::to_string(kMaxAliasNodes) + " nodes in total");
      anchors_[anchor] = std::move(stored);
    }
    if (stack_.empty()) {
      root_ = std::move(node);
      has_root_ = true;
      return;
    }
    Frame& top = stack_.back();
    if (top.node.kind == Node::Kind::kSequence) {
      top.node.items.push_back(std::move(node));
    } else if (!top.has_key) {
      if (node.kind != Node::Kind::kScalar)
        throw SceneError(source_, node.where.line, node.where.column, Path(),
                         "map keys must be plain strings");
      top.pending.key = std::move(node.scalar);
      top.pending.key_where = node.where;
      top.has_key = true;
    } else {
      // an empty value ("key:") has no position of its own: point at its key
      if (node.kind == Node::Kind::kNull) node.where = top.pending.key_where;
      top.pending.value = std::move(node);
      top.node.entries.push_back(std::move(top.pending));
      top.pending = Entry{};
      top.has_key = false;
    }
  }

  const std::string& source_;
  std::vector<Frame> stack_;
  std::unordered_map<YAML::anchor_t, Stored> anchors_;
  std::unordered_set<YAML::anchor_t> open_anchors_;
  size_t alias_nodes_ = 0;
  int documents_ = 0;
  Node root_;
  bool has_root_ = false;
};

void EmitNode(YAML::Emitter& out, const Node& node) {
  switch (node.kind) {
    case Node::Kind::kNull:
      out << YAML::Null;
      break;
    case Node::Kind::kScalar:
      if (node.plain)
        out << node.scalar;
      else
        out << YAML::DoubleQuoted << node.scalar;
      break;
    case Node::Kind::kSequence:
      if (node.flow) out << YAML::Flow;
      out << YAML::BeginSeq;
      for (const Node& item : node.items) EmitNode(out, item);
      out << YAML::EndSeq;
      break;
    case Node::Kind::kMap:
      if (node.flow) out << YAML::Flow;
      out << YAML::BeginMap;
      for (const Entry& entry : node.entries) {
        out << YAML::Key << entry.key << YAML::Value;
        EmitNode(out, entry.value);
      }
      out << YAML::EndMap;
      break;
  }
}

}  // namespace

Node Node::Null() { return Node{}; }

Node Node::Scalar(std::string text, bool plain_scalar) {
  Node node;
  node.kind = Kind::kScalar;
  node.scalar = std::move(text);
  node.plain = plain_scalar;
  return node;
}

Node Node::Sequence(bool flow_style) {
  Node node;
  node.kind = Kind::kSequence;
  node.flow = flow_style;
  return node;
}

Node Node::Map(bool flow_style) {
  Node node;
  node.kind = Kind::kMap;
  node.flow = flow_style;
  return node;
}

const Node* Node::Find(const std::string& key) const {
  for (const Entry& entry : entries)
    if (entry.key == key) return &entry.value;
  return nullptr;
}

Node* Node::Find(const std::string& key) {
  for (Entry& entry : entries)
    if (entry.key == key) return &entry.value;
  return nullptr;
}

Node& Node::Add(const std::string& key, Node value) {
  entries.push_back(Entry{key, value.where, std::move(value)});
  return entries.back().value;
}

Node Parse(const std::string& text, const std::string& source) {
  CheckUtf8(text, source);
  TreeBuilder builder(source);
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    if (parser.HandleNextDocument(builder)) parser.HandleNextDocument(builder);
  } catch (const YAML::ParserException& e) {
    const Location where = LocationOf(e.mark, source);
    throw SceneError(source, where.line, where.column, "", e.msg);
  } catch (const YAML::Exception& e) {
    throw SceneError(source, 0, 0, "", e.what());
  }
  Node root = builder.TakeRoot();  // null when the text holds no document
  if (!builder.has_root()) root.where = Location{source, 0, 0};
  return root;
}

std::string Emit(const Node& root, const std::vector<std::string>& comments) {
  YAML::Emitter out;
  out.SetIndent(2);
  EmitNode(out, root);
  std::string text;
  for (const std::string& line : comments) text += "# " + line + "\n";
  text += out.c_str();
  text += "\n";
  return text;
}

}  // namespace rt::yaml
