// gfxcore/io.h: reading and writing images through OpenImageIO, and loading glTF 2.0
// scenes through tinygltf (library gfxcore::io).
//
// A separate library (libgfxcore_io) so that programs that do not touch image files do
// not load OpenImageIO and its dependencies. Pixels are row-major (height, width,
// channels), row 0 at the top of the image. Thread safety: calls may run concurrently.
#pragma once

#include <gfxcore/export.h>
#include <gfxcore/scene_desc.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace gfxcore::io {

enum class PixelType { u8, f32 };

struct Image {
  int width = 0, height = 0, channels = 0;
  PixelType type = PixelType::u8;
  std::vector<std::uint8_t> bytes;  // width * height * channels elements of `type`
};

// Reads the first subimage of any format OpenImageIO reads (PNG, JPEG, EXR, HDR, TIFF, ...).
// 8-bit files give u8 pixels (values as stored, e.g. sRGB-encoded); every other bit depth
// gives f32 (integers normalized to [0, 1], floating point as stored). Only a regular file
// is opened (not a FIFO, directory or device); before any pixel is allocated, the header
// may claim at most 65536 pixels a side, 16 channels and 2 GiB of decoded pixels, and an
// OpenEXR file's headers are checked before OpenEXR sees them (attributes inside the file,
// data windows within that size, at most 2^22 tiles a part). Throws
// std::runtime_error naming the file and the reason (OpenImageIO's or the limit).
GFXCORE_API Image read_image(const std::string& path);

// Writes pixels; the format follows the file extension. f32 pixels go to 8-bit formats
// (PNG, JPEG) clamped to [0, 1] and rounded; EXR and HDR keep floats. The file is encoded
// in memory, written to a temporary file in the same folder, flushed (fsync) and renamed
// onto `path`: the path holds its old file or the complete new one, never a part, and no
// temporary file is left on failure (an existing file is replaced, with default
// permissions; a symbolic link at `path` is replaced, not followed). Throws
// std::invalid_argument for bad sizes and FileError naming the file for everything else:
// no writer for the extension, a missing or read-only folder, a size the format cannot
// hold, a write error such as a full disk. Cost: the encoded file is held in memory.
GFXCORE_API void write_image(const std::string& path, const void* pixels, int width, int height, int channels,
                             PixelType type);

// Throws the FileError write_image would throw for `path` alone (no writer for the
// extension, the folder missing or not writable, `path` a folder), without writing: a
// check to run before the work that produces the pixels.
GFXCORE_API void check_image_output(const std::string& path);

// A file that could not be read (missing, unreadable, empty) or may not be (see LoadOptions):
// the file itself or one it references (a glTF buffer or image), or one that could not be
// written. Other bad data throws plain std::runtime_error.
struct FileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// What a model loader may read, and how much (load_gltf; the coming mesh loaders take it too).
// Files: a model reads only files inside its own folder or an allowed one, decided after
// percent-decoding its URIs, normalizing them and resolving symlinks (an absolute URI or a
// "../" that leaves these folders is refused, and nothing is looked up relative to the
// current directory). Only regular files are read, and their size is checked before reading.
struct LoadOptions {
  // Folders, besides the model's own, whose files (and those of their subfolders) a model
  // may reference. Each must be an existing folder, else std::invalid_argument.
  std::vector<std::string> allow_paths;
  // The bytes of all files read together: the model file and every buffer and image file it
  // references. A file that would go past this, or a buffer file larger than its byteLength
  // plus 4 KiB of padding, is refused from its size before it is read.
  std::uint64_t max_file_bytes = std::uint64_t(1) << 32;
  // Decode budget: what accessors, images, textures and instances may expand to together
  // (charged before each allocation, 8 bytes per accessor component as decoded):
  // decode_bytes_base + decode_bytes_per_input_byte * (bytes of the files read), at most
  // max_decode_bytes. A small file naming a huge accessor (or one accessor from many
  // meshes) is refused instead of allocating gigabytes.
  std::uint64_t decode_bytes_base = std::uint64_t(512) << 20;
  std::uint64_t decode_bytes_per_input_byte = 256;
  std::uint64_t max_decode_bytes = std::uint64_t(8) << 30;
};

// Loads a glTF 2.0 file (.gltf with external or data: URI buffers and images, or .glb) into
// a RenderScene, through tinygltf; images are decoded once by OpenImageIO.
// - Meshes: every triangle primitive (mode 4; strips 5 and fans 6 become triangle lists)
//   is one Mesh with its material; points and lines are skipped with a warning. Indices
//   of any width; strided, interleaved, normalized and sparse accessors. Positions,
//   normals and tangents as stored (object space); missing normals stay empty.
// - The default scene's nodes (scene, else scene 0, else every root node): each node with
//   a mesh gives one Instance per Mesh of it, with the node's world transform (composed in
//   double precision; a negative determinant is kept as is). EXT_mesh_gpu_instancing
//   gives one Instance per instance and Mesh; a placement with a zero determinant (a
//   zero scale hides a node) gives none. Nodes with a camera or a KHR_lights_punctual
//   light give a Camera or Light (spot lights become point lights, light ranges are
//   ignored). Skins, morph targets, animations and KHR_texture_transform are not read.
// - What was skipped or approximated goes to RenderScene::warnings.
// - Materials: metallic-roughness with every texture slot, alpha mode, double-sidedness,
//   KHR_materials_unlit / _transmission / _ior / _emissive_strength. One Texture per
//   (image, sampler, color space); 16-bit images become float textures.
// - Files and limits: see LoadOptions. Before tinygltf parses, JSON (a .gltf, a GLB's JSON
//   chunk) may nest at most 64 levels (its parser recurses per level), a GLB's header and
//   every chunk must lie inside the file, and a sparse byteOffset must fit an int (tinygltf
//   2.7 wraps larger ones). Images in a model follow read_image's header limits and the
//   decode budget. Without a scene, a node hierarchy with no root (a cycle) is an error.
// Errors name the file and what is wrong: FileError when a file cannot be read or may not be
// (outside the allowed folders, not a regular file, too large; named by its URI), otherwise
// std::runtime_error (malformed JSON, an accessor out of its buffer, an index past the
// vertex count, an attribute count mismatch, an unsupported extension in
// extensionsRequired, an undecodable image, a material factor out of material_problem's
// ranges, a limit above or the decode budget passed); std::invalid_argument for an
// allow_paths entry that is not a folder. Malformed input never reads out of bounds.
// Thread safety: calls may run concurrently. Cost: linear in the file size, plus decoding
// and mip generation of the used images.
GFXCORE_API RenderScene load_gltf(const std::string& path, const LoadOptions& options = {});

}  // namespace gfxcore::io
