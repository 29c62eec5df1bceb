// The one file of regiontrack that includes yaml-cpp: YAML text <-> rt::yaml::Node.
#include "scenes/yaml_tree.h"

#include <yaml-cpp/yaml.h>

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

Node Convert(const YAML::Node& in, const std::string& source, const std::string& path) {
  Node out;
  out.where = LocationOf(in.Mark(), source);
  switch (in.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null:
      out.kind = Node::Kind::kNull;
      break;
    case YAML::NodeType::Scalar: {
      // "?" is a plain scalar, "!" a quoted one; !!str is a string; other tags we do not know
      const std::string& tag = in.Tag();
      out.kind = Node::Kind::kScalar;
      out.scalar = in.Scalar();
      if (tag == "?") {
        out.plain = true;
      } else if (tag == "!" || tag == "tag:yaml.org,2002:str") {
        out.plain = false;
      } else {
        throw SceneError(source, out.where.line, out.where.column, path,
                         "unsupported YAML tag '" + tag + "'");
      }
      break;
    }
    case YAML::NodeType::Sequence: {
      out.kind = Node::Kind::kSequence;
      int index = 0;
      for (const YAML::Node& item : in) {
        const std::string item_path =
            path.empty() ? std::to_string(index) : path + "." + std::to_string(index);
        out.items.push_back(Convert(item, source, item_path));
        ++index;
      }
      break;
    }
    case YAML::NodeType::Map: {
      out.kind = Node::Kind::kMap;
      for (auto it = in.begin(); it != in.end(); ++it) {
        const Location key_where = LocationOf(it->first.Mark(), source);
        if (!it->first.IsScalar())
          throw SceneError(source, key_where.line, key_where.column, path,
                           "map keys must be plain strings");
        Entry entry;
        entry.key = it->first.Scalar();
        entry.key_where = key_where;
        const std::string value_path = path.empty() ? entry.key : path + "." + entry.key;
        entry.value = Convert(it->second, source, value_path);
        // an empty value ("key:") has no position of its own: point at its key
        if (entry.value.kind == Node::Kind::kNull) entry.value.where = key_where;
        out.entries.push_back(std::move(entry));
      }
      break;
    }
  }
  return out;
}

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
  YAML::Node document;
  try {
    document = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    const Location where = LocationOf(e.mark, source);
    throw SceneError(source, where.line, where.column, "", e.msg);
  } catch (const YAML::Exception& e) {
    throw SceneError(source, 0, 0, "", e.what());
  }
  return Convert(document, source, "");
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
