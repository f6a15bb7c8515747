// Debug preview of one dataset sample: an orthographic front + side view of the posed
// body (grey) and the draped garment (colour), rasterised on the CPU (core/geom/raster.h),
// written as PNG (through core/io, when the build has OpenCV) or binary PPM. No GL.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace pd {

struct PreviewMesh {
  std::vector<float> vertices;  // V*3
  std::vector<int32_t> faces;   // F*3
  float rgb[3] = {0.7f, 0.7f, 0.7f};
};

// Renders `meshes` into a (2*size) x size RGB image (front view | side view from +X).
std::vector<uint8_t> render_preview(const std::vector<PreviewMesh>& meshes, int size);
void write_ppm(const std::string& path, const std::vector<uint8_t>& rgb, int width, int height);
// PNG (".png": core/io's OpenCV writer; pd::Error when the build has no OpenCV) or PPM
// (any other extension) by the extension; atomic.
void write_preview(const std::string& path, const std::vector<uint8_t>& rgb, int width, int height);

// Renders outfit `outfit_index`, sample `pose_index` of a dataset with `body_path` (empty = default body).
void preview_dataset_sample(const std::string& dataset_dir, int outfit_index, int pose_index,
                            const std::string& body_path, const std::string& out_image, int size = 400);

}  // namespace pd
