// Mesh files through assimp (mesh_loader.h).
#include "mesh/mesh_loader.h"

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "base/text.h"
#include "fileio/file_reader.h"

namespace ibrac {
namespace {

constexpr const char* kMeshExtensions[] = {".obj", ".ply", ".stl", ".gltf", ".glb", ".off"};
constexpr size_t kMaxNodes = size_t{1} << 20;
constexpr size_t kMaxMaterials = 60000;  // leaves room for the ground's two in uint16_t

struct Extension {
  std::string inner;  // ".ply" for "dragon.PLY.gz"
  bool gzipped = false;
};

Extension extension_of(const std::string& path) {
  std::string name = ascii_lower(std::filesystem::path(path).filename().string());
  Extension e;
  if (name.size() > 3 && name.ends_with(".gz")) {
    e.gzipped = true;
    name.resize(name.size() - 3);
  }
  const size_t dot = name.rfind('.');
  if (dot != std::string::npos && dot > 0) e.inner = name.substr(dot);
  return e;
}

// The formats we test (kMeshExtensions) and every other one assimp has an importer for
// (Collada, FBX, 3DS, Blender, X3D, ...): a crash in one of those costs only the child process
// that reads the file (isolated_reader.h).
bool known_extension(const std::string& ext) {
  if (std::find(std::begin(kMeshExtensions), std::end(kMeshExtensions), ext) !=
      std::end(kMeshExtensions))
    return true;
  if (ext.size() < 2 || ext.size() > 16) return false;
  static const Assimp::Importer* const importer = new Assimp::Importer();  // read-only after
  return importer->IsExtensionSupported(ext);
}

// Assimp's messages may span lines; a Status is one line.
std::string one_line(std::string s) {
  for (char& c : s) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s.empty() ? "assimp gave no reason" : s;
}

// Checks made before assimp sees a PLY or OFF file, for what assimp 5.2 itself gets wrong: its
// PLY reader loops forever on a header with no "end_header" line or one that is not a line of
// PLY keywords ending in a newline (each header line must start with one), and both readers
// allocate the element counts their headers claim before reading any data. A count larger than the
// file's size in bytes (each element takes at least one) is refused. A header line starts
// after a \n only (assimp's line reader skips from a \r, \f or NUL to the next \n), and
// numbers are read as assimp's strtoul10 reads them (leading digits, 32 bits).
constexpr size_t kMaxHeaderBytes = size_t{1} << 20;

uint32_t leading_number(std::string_view s, size_t* pos) {
  uint32_t v = 0;
  while (*pos < s.size() && s[*pos] >= '0' && s[*pos] <= '9')
    v = v * 10 + static_cast<uint32_t>(s[(*pos)++] - '0');
  return v;
}

std::string count_too_large(const std::string& path, const char* what, uint32_t count,
                            uint64_t file_bytes) {
  return path + ": " + what + " header claims " + std::to_string(count) +
         " elements, more than a " + std::to_string(file_bytes) + "-byte file can hold";
}

Status check_ply_header(const std::string& path, std::string_view head, uint64_t file_bytes) {
  size_t pos = 0;
  int line_number = 0;  // counts the lines that are not blank
  while (pos < head.size()) {
    size_t end = head.find('\n', pos);
    if (end == std::string_view::npos) end = head.size();
    std::string_view line = head.substr(pos, end - pos);
    pos = end + 1;
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string_view::npos) continue;
    line.remove_prefix(first);
    auto keyword = [&](std::string_view k) {
      return line.starts_with(k) &&
             (line.size() == k.size() ||
              std::string_view(" \t\r\f\0", 5).find(line[k.size()]) != std::string_view::npos);
    };
    ++line_number;
    if (keyword("end_header")) {
      // assimp 5.2's PLY reader loops forever on some headers whose end_header line is the
      // file's last bytes (fuzz/README.md, sixth campaign); the format ends it with a newline.
      if (end == head.size())
        return corrupt(path + ": PLY header's end_header line (line " +
                       std::to_string(line_number) + ") has no line end");
      return Status::Ok();
    }
    if (!keyword("ply") && !keyword("format") && !keyword("comment") && !keyword("obj_info") &&
        !keyword("element") && !keyword("property"))
      return corrupt(path + ": PLY header line " + std::to_string(line_number) +
                     " starts with none of ply, format, comment, obj_info, element, property, "
                     "end_header");
    if (keyword("element")) {
      // "element NAME COUNT"
      size_t p = line.find_first_not_of(" \t", 7);
      if (p != std::string_view::npos) p = line.find_first_of(" \t", p);
      if (p != std::string_view::npos) p = line.find_first_not_of(" \t", p);
      if (p == std::string_view::npos) continue;
      const uint32_t count = leading_number(line, &p);
      if (count > file_bytes)
        return limit_exceeded(count_too_large(path, "PLY", count, file_bytes));
    }
  }
  return corrupt(path + ": PLY header has no end_header line in its first 1 MiB");
}

Status check_off_header(const std::string& path, std::string_view head, uint64_t file_bytes) {
  size_t p = 0;
  auto next_token = [&] {
    while (p < head.size()) {
      const char c = head[p];
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f') {
        ++p;
      } else if (c == '#') {
        while (p < head.size() && head[p] != '\n') ++p;
      } else {
        break;
      }
    }
  };
  next_token();
  // [ST][C][N][4][n]OFF, optional; "n" puts the dimension before the counts.
  size_t q = p;
  auto take = [&](std::string_view t) {
    if (head.substr(q).starts_with(t)) {
      q += t.size();
      return true;
    }
    return false;
  };
  take("ST");
  take("C");
  take("N");
  take("4");
  const bool dimension = take("n");
  if (take("OFF")) {
    p = q;
    next_token();
    if (dimension) {
      leading_number(head, &p);
      next_token();
    }
  } else {
    // No OFF: assimp reads the counts from where the prefix letters ended (a "4" taken for the
    // homogeneous prefix is lost from the vertex count), after spaces and comments.
    p = q;
    next_token();
  }
  const uint32_t vertices = leading_number(head, &p);
  next_token();
  const uint32_t faces = leading_number(head, &p);
  for (const uint32_t count : {vertices, faces})
    if (count > file_bytes) return limit_exceeded(count_too_large(path, "OFF", count, file_bytes));
  return Status::Ok();
}

// Welds vertices by exact position: STL and assimp's OBJ reader store every corner on its own.
struct PositionKey {
  uint64_t x, y, z;
  bool operator==(const PositionKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct PositionKeyHash {
  size_t operator()(const PositionKey& k) const {
    uint64_t h = k.x * 0x9e3779b97f4a7c15ull;
    h = (h ^ (h >> 29) ^ k.y) * 0xbf58476d1ce4e5b9ull;
    h = (h ^ (h >> 32) ^ k.z) * 0x94d049bb133111ebull;
    return static_cast<size_t>(h ^ (h >> 31));
  }
};
PositionKey key_of(const Vec3& p) {
  // +0.0 and -0.0 are the same point.
  auto bits = [](double v) {
    if (v == 0) v = 0;
    uint64_t u;
    std::memcpy(&u, &v, sizeof u);
    return u;
  };
  return {bits(p.x), bits(p.y), bits(p.z)};
}

// Row-major 4x4 in double, as aiMatrix4x4 (column vectors: p' = M p).
using Matrix = std::array<double, 16>;
constexpr Matrix kIdentity = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

Matrix to_matrix(const aiMatrix4x4& m) {
  return {m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4,
          m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4};
}
Matrix multiply(const Matrix& a, const Matrix& b) {
  Matrix c{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) c[4 * i + j] += a[4 * i + k] * b[4 * k + j];
  return c;
}
Vec3 transform(const Matrix& m, const aiVector3D& v) {
  const double x = v.x, y = v.y, z = v.z;
  const double w = m[12] * x + m[13] * y + m[14] * z + m[15];
  Vec3 p(m[0] * x + m[1] * y + m[2] * z + m[3], m[4] * x + m[5] * y + m[6] * z + m[7],
         m[8] * x + m[9] * y + m[10] * z + m[11]);
  return (w == 1.0) ? p : p / w;
}

// The model's own color when the file gives one; assimp's placeholder gets a warm clay.
Material material_from(const aiMaterial* am) {
  Material m;
  m.albedo = Vec3(0.80, 0.66, 0.52);
  m.specular = 0.25;
  m.shininess = 48;
  if (!am) return m;
  aiString name;
  // Assimp's placeholder: "DefaultMaterial" (OBJ without .mtl, STL) or unnamed white (PLY).
  if (am->Get(AI_MATKEY_NAME, name) != AI_SUCCESS || name.length == 0 ||
      std::strcmp(name.C_Str(), AI_DEFAULT_MATERIAL_NAME) == 0)
    return m;
  aiColor4D c;
  if (am->Get(AI_MATKEY_BASE_COLOR, c) == AI_SUCCESS ||
      am->Get(AI_MATKEY_COLOR_DIFFUSE, c) == AI_SUCCESS) {
    const Vec3 a(c.r, c.g, c.b);
    if (std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z))
      m.albedo = vmin(vmax(a, Vec3(0, 0, 0)), Vec3(1, 1, 1));
  }
  return m;
}

class MeshCollector {
 public:
  MeshCollector(const std::string& path, const aiScene* scene) : path_(path), scene_(scene) {}

  Status collect() {
    if (!scene_->mRootNode) return corrupt(path_ + ": the file has no scene graph");
    // Iterative walk: a hostile file's node depth must not reach the call stack.
    std::vector<std::pair<const aiNode*, Matrix>> stack;
    stack.emplace_back(scene_->mRootNode, to_matrix(scene_->mRootNode->mTransformation));
    size_t visited = 0;
    while (!stack.empty()) {
      const auto [node, m] = stack.back();
      stack.pop_back();
      if (++visited > kMaxNodes)
        return limit_exceeded(path_ + ": more than " + std::to_string(kMaxNodes) + " scene nodes");
      for (unsigned i = 0; i < node->mNumMeshes; ++i) {
        const unsigned index = node->mMeshes[i];
        if (index >= scene_->mNumMeshes || !scene_->mMeshes[index])
          return corrupt(path_ + ": a node refers to mesh " + std::to_string(index) + " of " +
                         std::to_string(scene_->mNumMeshes));
        IBRAC_RETURN_IF_ERROR(add_mesh(*scene_->mMeshes[index], m));
      }
      for (unsigned i = 0; i < node->mNumChildren; ++i) {
        const aiNode* child = node->mChildren[i];
        if (child) stack.emplace_back(child, multiply(m, to_matrix(child->mTransformation)));
      }
    }
    if (mesh_.triangles.empty()) return corrupt(path_ + ": the file holds no triangles");
    if (!uses_material_) mesh_.material_of_triangle.clear();
    return Status::Ok();
  }

  TriangleMesh take() { return std::move(mesh_); }

 private:
  Status add_mesh(const aiMesh& am, const Matrix& m) {
    if (!am.mVertices && am.mNumVertices > 0) return corrupt(path_ + ": a mesh has no vertices");
    const uint16_t material = material_index(am.mMaterialIndex);
    std::vector<uint32_t> remap(am.mNumVertices, UINT32_MAX);
    for (unsigned f = 0; f < am.mNumFaces; ++f) {
      const aiFace& face = am.mFaces[f];
      if (face.mNumIndices != 3 || !face.mIndices) continue;  // points and lines
      std::array<uint32_t, 3> tri;
      for (int k = 0; k < 3; ++k) {
        const unsigned v = face.mIndices[k];
        if (v >= am.mNumVertices)
          return corrupt(path_ + ": a face refers to vertex " + std::to_string(v) + " of " +
                         std::to_string(am.mNumVertices));
        if (remap[v] == UINT32_MAX) {
          const Vec3 p = transform(m, am.mVertices[v]);
          if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            return corrupt(path_ + ": vertex " + std::to_string(v) +
                           " has a non-finite coordinate");
          const auto [it, inserted] =
              weld_.try_emplace(key_of(p), static_cast<uint32_t>(mesh_.positions.size()));
          if (inserted) mesh_.positions.push_back(p);
          remap[v] = it->second;
        }
        tri[k] = remap[v];
      }
      if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) continue;
      if (mesh_.triangles.size() >= kMaxFileTriangles)
        return limit_exceeded(path_ + ": more than " + std::to_string(kMaxFileTriangles) +
                              " triangles");
      mesh_.triangles.push_back(tri);
      mesh_.material_of_triangle.push_back(material);
      if (material != 0) uses_material_ = true;
    }
    return Status::Ok();
  }

  uint16_t material_index(unsigned file_index) {
    const auto it = material_map_.find(file_index);
    if (it != material_map_.end()) return it->second;
    if (mesh_.materials.size() >= kMaxMaterials) return 0;
    const aiMaterial* am = (file_index < scene_->mNumMaterials && scene_->mMaterials)
                               ? scene_->mMaterials[file_index]
                               : nullptr;
    const uint16_t index = static_cast<uint16_t>(mesh_.materials.size());
    mesh_.materials.push_back(material_from(am));
    material_map_.emplace(file_index, index);
    return index;
  }

  const std::string& path_;
  const aiScene* scene_;
  TriangleMesh mesh_;
  std::unordered_map<PositionKey, uint32_t, PositionKeyHash> weld_;
  std::unordered_map<unsigned, uint16_t> material_map_;
  bool uses_material_ = false;
};

}  // namespace

bool is_mesh_file(const std::string& path) {
  return known_extension(extension_of(path).inner);
}

StatusOr<TriangleMesh> read_mesh_file_in_process(const std::string& path, const SniffedFile* as) {
  Extension ext = extension_of(path);
  // A file whose bytes name another format than its extension is read from memory, with the
  // format its bytes show as assimp's hint (assimp's ReadFile would go by the name).
  bool in_memory = ext.gzipped;
  if (as && as->format != FileFormat::kUnknown &&
      (ext.inner != file_format_extension(as->format) || ext.gzipped != as->gzipped)) {
    ext = Extension{file_format_extension(as->format), as->gzipped};
    in_memory = true;
  }
  if (!known_extension(ext.inner))
    return unsupported(path + ": unknown mesh format '" + ext.inner +
                       "' (expected .obj .ply .stl .gltf .glb .off or another format assimp "
                       "reads, such as .dae .fbx .3ds .blend .x3d, optionally .gz)");
  IBRAC_ASSIGN_OR_RETURN(const uint64_t file_bytes, regular_file_size(path));
  std::vector<uint8_t> inflated;
  if (in_memory) {
    if (ext.gzipped) {
      IBRAC_ASSIGN_OR_RETURN(inflated, read_gzip_file(path, kMaxInflatedBytes));
    } else {
      IBRAC_ASSIGN_OR_RETURN(inflated, read_file(path, kMaxInflatedBytes));
    }
    if (inflated.empty()) return corrupt(path + ": the file holds no triangles (empty)");
  }
  if (ext.inner == ".ply" || ext.inner == ".off") {
    const uint64_t bytes = in_memory ? inflated.size() : file_bytes;
    std::vector<uint8_t> plain_head;
    if (!in_memory) {
      IBRAC_ASSIGN_OR_RETURN(plain_head,
                             read_file_range(path, 0, std::min<uint64_t>(bytes, kMaxHeaderBytes)));
    }
    const std::vector<uint8_t>& source = in_memory ? inflated : plain_head;
    const std::string_view head(reinterpret_cast<const char*>(source.data()),
                                std::min<size_t>(source.size(), kMaxHeaderBytes));
    IBRAC_RETURN_IF_ERROR(ext.inner == ".ply" ? check_ply_header(path, head, bytes)
                                              : check_off_header(path, head, bytes));
  }
  Assimp::Importer importer;
  // Positions are all we use; the rest would only cost memory. Vertices are joined by
  // MeshCollector, by exact position: assimp's JoinIdenticalVertices compares attributes too
  // and merges a NaN vertex into a neighbour, hiding the damage.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS,
                              aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
                                  aiComponent_COLORS | aiComponent_TEXCOORDS |
                                  aiComponent_BONEWEIGHTS | aiComponent_ANIMATIONS |
                                  aiComponent_TEXTURES | aiComponent_LIGHTS | aiComponent_CAMERAS);
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_NO_SKELETON_MESHES, true);
  // Read and validate first, triangulate after: assimp 5.2's TriangulateProcess aborts the
  // whole process on an assertion when a mesh has empty faces (its PLY reader makes them from a
  // malformed file; validation lets them through) or when mPrimitiveTypes claims polygons the
  // mesh does not have. Such files are refused, and the flags recomputed from the faces.
  const unsigned read_flags = aiProcess_ValidateDataStructure | aiProcess_RemoveComponent;
  const aiScene* scene = nullptr;
  bool empty_face = false;
  try {
    if (in_memory) {
      scene = importer.ReadFileFromMemory(inflated.data(), inflated.size(), read_flags,
                                          ext.inner.substr(1).c_str());
    } else {
      scene = importer.ReadFile(path, read_flags);
    }
    for (unsigned i = 0; scene && i < scene->mNumMeshes; ++i) {
      aiMesh* mesh = scene->mMeshes[i];  // the importer's own scene, not a copy
      if (!mesh) continue;
      unsigned types = 0;
      for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
        const unsigned n = mesh->mFaces[f].mNumIndices;
        empty_face = empty_face || n == 0;
        types |= n == 1   ? unsigned{aiPrimitiveType_POINT}
                 : n == 2 ? unsigned{aiPrimitiveType_LINE}
                 : n == 3 ? unsigned{aiPrimitiveType_TRIANGLE}
                          : unsigned{aiPrimitiveType_POLYGON};
      }
      mesh->mPrimitiveTypes = types;
    }
    if (scene && !empty_face)
      scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_SortByPType);
  } catch (const std::exception& e) {
    return corrupt(path + ": assimp: " + one_line(e.what()));
  } catch (...) {
    return corrupt(path + ": assimp failed");
  }
  if (!scene) return corrupt(path + ": assimp: " + one_line(importer.GetErrorString()));
  if (empty_face) return corrupt(path + ": a face has no vertices");
  MeshCollector collector(path, scene);
  IBRAC_RETURN_IF_ERROR(collector.collect());
  return collector.take();
}

void place_on_ground(TriangleMesh* mesh, double size) {
  const Aabb box = triangle_bounds(*mesh);
  if (box.empty()) return;
  const Vec3 e = box.extent();
  const double largest = std::max({e.x, e.y, e.z});
  const double scale = largest > 0 ? size / largest : 1.0;
  const Vec3 anchor(box.center().x, box.lo.y, box.center().z);
  for (Vec3& p : mesh->positions) p = (p - anchor) * scale;
}

void add_ground_plane(TriangleMesh* mesh) {
  const Aabb box = triangle_bounds(*mesh);
  const Vec3 c = box.empty() ? Vec3(0, 0, 0) : box.center();
  const Vec3 e = box.empty() ? Vec3(2, 2, 2) : box.extent();
  const double footprint = std::max({e.x, e.z, 0.5 * e.y, 1e-9});
  const double half = 1.1 * footprint;
  const double y = (box.empty() ? 0.0 : box.lo.y) - 1e-3 * std::max({e.x, e.y, e.z});
  if (mesh->materials.empty()) mesh->materials.push_back(Material{});
  const uint16_t light = static_cast<uint16_t>(mesh->materials.size());
  mesh->materials.push_back(Material{Vec3(0.62, 0.62, 0.60), 0.15, 60, 0.18});
  mesh->materials.push_back(Material{Vec3(0.36, 0.37, 0.40), 0.15, 60, 0.18});
  // Corner and edges chosen so that the quads face +y: cross(edge_u, edge_v) = +y.
  append_checker_quad(mesh, Vec3(c.x - half, y, c.z + half), Vec3(2 * half, 0, 0),
                      Vec3(0, 0, -2 * half), 10, 10, light, light + 1);
}

StatusOr<MeshScene> load_mesh_file_scene(const std::string& path, const MeshSettings& settings,
                                         const SniffedFile* as) {
  MeshScene scene;
  IBRAC_ASSIGN_OR_RETURN(scene.mesh, read_mesh_file(path, as));
  // A proper rotation keeps the triangles' winding, so front faces stay front faces.
  const AxisRotation up = rotation(settings.up);
  if (!up.identity())
    for (Vec3& p : scene.mesh.positions) p = up.apply(p);
  place_on_ground(&scene.mesh);
  if (settings.floor) {
    scene.ground_begin = static_cast<uint32_t>(scene.mesh.triangles.size());
    add_ground_plane(&scene.mesh);
    scene.ground_end = static_cast<uint32_t>(scene.mesh.triangles.size());
  }
  scene.ambient = Vec3(0.20, 0.21, 0.24);
  scene.frame_model = true;
  return scene;
}

StatusOr<std::shared_ptr<const ModelRenderer>> load_mesh_scene(const std::string& path,
                                                               const MeshSettings& settings,
                                                               const SniffedFile* as) {
  IBRAC_ASSIGN_OR_RETURN(MeshScene scene, load_mesh_file_scene(path, settings, as));
  auto renderer = make_mesh_renderer(std::move(scene), settings);
  if (!renderer.ok()) return renderer.status().with_context(path);
  return renderer;
}

}  // namespace ibrac
