#include "hopperdem/io/stl.hpp"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>

#include "hopperdem/io/atomic_file.hpp"
#include "hopperdem/errors.hpp"

namespace hopperdem::io {

namespace {

// The file's first bytes and size, and whether it is binary by its size (the test assimp
// makes too: an ASCII file whose size happens to match is vanishingly rare).
struct Layout {
  std::uintmax_t size = 0;
  bool starts_with_solid = false;
  bool control_bytes = false;  // past the 80-byte header: not text, so binary
  bool binary_size = false;
  std::uint32_t declared = 0;  // a binary file's triangle count
};

Layout layout_of(const std::filesystem::path& file, const std::string& name) {
  std::ifstream in(file, std::ios::binary);
  std::error_code error;
  const std::uintmax_t size = std::filesystem::file_size(file, error);
  if (!in || error || std::filesystem::is_directory(file))
    throw InputError(fmt::format("cannot read STL file '{}': no such file or not readable", name));
  char header[1024] = {};
  in.read(header, sizeof header);
  Layout layout;
  layout.size = size;
  std::string start(header, static_cast<std::size_t>(std::min<std::uintmax_t>(size, 84)));
  start.erase(0, start.find_first_not_of(" \t\r\n"));
  layout.starts_with_solid = start.rfind("solid", 0) == 0;
  for (std::uintmax_t k = 80; k < std::min<std::uintmax_t>(size, sizeof header); ++k) {
    const auto c = static_cast<unsigned char>(header[k]);
    layout.control_bytes |= c < 9 || (c > 13 && c < 32);
  }
  if (size >= 84) {
    std::memcpy(&layout.declared, header + 80, sizeof layout.declared);
    layout.binary_size = size == 84 + 50 * static_cast<std::uintmax_t>(layout.declared);
  }
  return layout;
}

bool ends_with_endsolid(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::streamoff>(in.tellg());
  const std::streamoff tail = std::min<std::streamoff>(size, 4096);
  std::string end(static_cast<std::size_t>(tail), '\0');
  in.seekg(size - tail);
  in.read(end.data(), tail);
  return end.find("endsolid") != std::string::npos;
}

}  // namespace

TriangleMesh read_stl(const std::filesystem::path& file, StlReport* report) {
  const std::string name = file.string();
  const Layout layout = layout_of(file, name);
  if (!layout.binary_size) {
    if (!layout.starts_with_solid || layout.control_bytes) {
      if (layout.size < 84)
        throw InputError(fmt::format("STL file '{}' is not an STL file: {} bytes, without the 'solid' of an ASCII "
                                     "file or the 84-byte header of a binary one",
                                     name, layout.size));
      throw InputError(fmt::format("STL file '{}' is a truncated or damaged binary STL: its header declares {} "
                                   "triangles, which take 84 + 50 × {} = {} bytes, but the file has {}",
                                   name, layout.declared, layout.declared, 84 + 50 * std::uintmax_t{layout.declared},
                                   layout.size));
    }
    if (!ends_with_endsolid(file))
      throw InputError(fmt::format("STL file '{}' is a truncated ASCII STL: it does not end with 'endsolid'", name));
  }

  if (layout.binary_size && layout.declared == 0) throw InputError(fmt::format("STL file '{}' holds no triangles", name));

  Assimp::Importer importer;
  // Normals off before corners are welded: STL gives each corner its face's normal, and
  // corners with different normals would not be joined.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS | aiComponent_COLORS |
                                                          aiComponent_TEXCOORDS | aiComponent_TANGENTS_AND_BITANGENTS);
  const aiScene* scene = importer.ReadFile(name, aiProcess_RemoveComponent | aiProcess_JoinIdenticalVertices);
  if (!scene)
    throw InputError(fmt::format("STL file '{}' cannot be read: {}", name, importer.GetErrorString()));

  TriangleMesh mesh;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh& part = *scene->mMeshes[m];
    const auto first = static_cast<std::uint32_t>(mesh.vertices.size());
    for (unsigned v = 0; v < part.mNumVertices; ++v) {
      const aiVector3D& x = part.mVertices[v];
      if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z))
        throw InputError(fmt::format("STL file '{}': a corner of a triangle has a coordinate that is not a number "
                                     "({}, {}, {})",
                                     name, x.x, x.y, x.z));
      mesh.vertices.push_back({{x.x, x.y, x.z}});
    }
    for (unsigned f = 0; f < part.mNumFaces; ++f) {
      const aiFace& face = part.mFaces[f];
      if (face.mNumIndices != 3) continue;  // STL holds triangles only
      mesh.triangles.push_back({first + face.mIndices[0], first + face.mIndices[1], first + face.mIndices[2]});
    }
  }
  if (mesh.triangles.empty()) throw InputError(fmt::format("STL file '{}' holds no triangles", name));

  // Degenerate triangles: no area to touch, and no plane to measure a fold by.
  Vec3 lower = mesh.vertices.front(), upper = lower;
  for (const Vec3& x : mesh.vertices)
    for (int k = 0; k < 3; ++k) lower[k] = std::min(lower[k], x[k]), upper[k] = std::max(upper[k], x[k]);
  const double tiny = 1e-12 * norm2(upper - lower);
  StlReport counts;
  counts.binary = layout.binary_size;
  std::vector<std::array<std::uint32_t, 3>> kept;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    if (triangle_area(mesh, t) > tiny) kept.push_back(mesh.triangles[t]);
  counts.degenerate = mesh.triangles.size() - kept.size();
  counts.triangles = kept.size();
  if (kept.empty()) throw InputError(fmt::format("STL file '{}': all its {} triangles have no area", name, counts.degenerate));
  mesh.triangles = std::move(kept);
  if (report) *report = counts;
  return mesh;
}

void write_stl(const std::filesystem::path& file, const TriangleMesh& mesh, const std::string& name) {
  std::string bytes(80, ' ');
  bytes.replace(0, std::min<std::size_t>(name.size() + 10, 80), ("hopperdem " + name).substr(0, 80));
  const auto count = static_cast<std::uint32_t>(mesh.triangles.size());
  bytes.append(reinterpret_cast<const char*>(&count), sizeof count);
  for (const auto& t : mesh.triangles) {
    const Vec3 a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
    const Vec3 n = cross(b - a, c - a);
    const double length = norm(n);
    for (const Vec3& x : {length > 0 ? (1.0 / length) * n : Vec3{}, a, b, c})
      for (int k = 0; k < 3; ++k) {
        const auto value = static_cast<float>(x[k]);
        bytes.append(reinterpret_cast<const char*>(&value), sizeof value);
      }
    bytes.append(2, '\0');  // attribute byte count
  }
  write_file_atomically(file, bytes);
}

}  // namespace hopperdem::io
