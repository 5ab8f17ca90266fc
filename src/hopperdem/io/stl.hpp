#pragma once
// STL files (ASCII and binary) as triangle meshes, read by assimp, with the file's faults
// turned into errors that say what is wrong: an unreadable or truncated file (a binary STL is
// 84 + 50 n bytes for its n triangles, whatever its header says), coordinates that are not
// numbers, a file without triangles. Degenerate (zero-area) triangles are dropped and counted.
#include <cstddef>
#include <filesystem>

#include "hopperdem/geometry/mesh.hpp"

namespace hopperdem::io {

struct StlReport {
  bool binary = false;
  std::size_t triangles = 0;  // kept
  std::size_t degenerate = 0;  // dropped: zero area (or below 1e-12 of the mesh's size squared)
};

// Corners shared by triangles are one vertex (welded where their coordinates are the same),
// so the triangles' edges are known. Throws InputError naming the file.
TriangleMesh read_stl(const std::filesystem::path& file, StlReport* report = nullptr);

// Writes the mesh as a binary STL (atomically); throws OutputError.
void write_stl(const std::filesystem::path& file, const TriangleMesh& mesh, const std::string& name);

}  // namespace hopperdem::io
