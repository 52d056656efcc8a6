#include "common/io/vtm_reader.h"

#include <filesystem>

#include "common/base/error.h"
#include "common/io/reader_support.h"
#include "common/io/xml_tokenizer.h"

namespace tessera {
namespace {

// What a leaf's extension says it holds, for the message that refuses it.
std::string leafKind(const std::string& ext) {
  if (ext == ".vtp") return "a .vtp file (PolyData: points, lines and surfaces, no volume cells)";
  if (ext == ".vti") return "a .vti file (ImageData)";
  if (ext == ".vtr") return "a .vtr file (RectilinearGrid)";
  if (ext == ".vts") return "a .vts file (StructuredGrid)";
  if (ext == ".vtt") return "a .vtt file (Table)";
  if (ext == ".vtk") return "a legacy .vtk file";
  if (ext == ".pvtu") return "a .pvtu file (a partitioned grid; list its pieces as leaves instead)";
  if (ext == ".vtm") return "a .vtm file (nested multiblock files are not followed)";
  if (ext.empty()) return "a file without an extension";
  return "a '" + ext + "' file";
}

}  // namespace

std::vector<std::string> vtmLeaves(const std::string& path) {
  reader::MappedFile file(path);
  reader::XmlTokenizer xml(file.view(), path);
  reader::XmlTag tag;
  std::string_view between;
  bool seen_root = false;
  size_t root = 0;
  std::vector<std::string> leaves;
  std::vector<std::string> block_names;  // the enclosing <Block> names, for messages
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  while (xml.next(tag, between)) {
    if (tag.end_tag) {
      if (tag.name == "Block" && !block_names.empty()) block_names.pop_back();
      continue;
    }
    if (!seen_root) {
      if (tag.name != "VTKFile")
        xml.fail(tag.begin, "expected <VTKFile> as the root element, found <" + tag.name + ">");
      const auto* type = tag.attribute("type");
      if (!type || *type != "vtkMultiBlockDataSet")
        xml.fail(tag.begin, "unsupported multiblock type '" + (type ? *type : std::string()) +
                                "'; a .vtm must be a vtkMultiBlockDataSet");
      seen_root = true;
      root = tag.begin;
    } else if (tag.name == "Block") {
      const auto* name = tag.attribute("name");
      if (!tag.self_closing) block_names.push_back(name ? *name : std::string());
    } else if (tag.name == "DataSet") {
      const auto* src = tag.attribute("file");
      if (!src || src->empty()) continue;  // an empty block
      const std::filesystem::path p(*src);
      const std::string ext = reader::lowercase(p.extension().string());
      if (ext != ".vtu") {
        // Named by its own name, or else by the block it sits in.
        std::string block;
        const auto* name = tag.attribute("name");
        if (name && !name->empty())
          block = " (block '" + *name + "')";
        else if (!block_names.empty() && !block_names.back().empty())
          block = " (in block '" + block_names.back() + "')";
        xml.fail(tag.begin, "the leaf '" + *src + "'" + block + " is " + leafKind(ext) +
                                "; only .vtu leaves (UnstructuredGrid) can be read");
      }
      leaves.push_back((p.is_absolute() ? p : dir / p).lexically_normal().string());
    }
  }
  if (!seen_root) xml.fail(0, "not a VTK XML file: no <VTKFile> element");
  if (leaves.empty()) xml.fail(root, "the .vtm has no leaf with a file (<DataSet file=\"...\"/>)");
  return leaves;
}

}  // namespace tessera
