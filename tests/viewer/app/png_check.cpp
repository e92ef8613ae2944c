// Checks the viewer's screenshots: enough non-background pixels, where they are, and that images
// of different display modes differ. Prints what it measured; exit code 1 when a check fails.
//
//   viewer_png_check foreground IMAGE MIN_FRACTION X0 Y0 X1 Y1
//       at least MIN_FRACTION of the pixels differ from the background colour (the corner pixel),
//       and their centroid lies in the box (fractions of width and height);
//   viewer_png_check differ MIN_FRACTION IMAGE...
//       every pair of images differs in at least MIN_FRACTION of the pixels.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "stb_image.h"

namespace {

struct Image {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;
  const unsigned char* at(int x, int y) const { return &rgb[(static_cast<std::size_t>(y) * width + x) * 3]; }
};

bool load(const std::string& path, Image& image) {
  int channels = 0;
  unsigned char* data = stbi_load(path.c_str(), &image.width, &image.height, &channels, 3);
  if (!data) {
    std::fprintf(stderr, "%s: cannot read PNG (%s)\n", path.c_str(), stbi_failure_reason());
    return false;
  }
  image.rgb.assign(data, data + static_cast<std::size_t>(image.width) * image.height * 3);
  stbi_image_free(data);
  return true;
}

int distance(const unsigned char* a, const unsigned char* b) {
  return std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]);
}

int foreground(int argc, char** argv) {
  if (argc != 8) return 2;
  Image image;
  if (!load(argv[2], image)) return 1;
  const double min_fraction = std::atof(argv[3]);
  const double box[4] = {std::atof(argv[4]), std::atof(argv[5]), std::atof(argv[6]), std::atof(argv[7])};
  const unsigned char* background = image.at(0, 0);
  std::size_t count = 0;
  double sx = 0, sy = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      if (distance(image.at(x, y), background) > 24) {
        ++count;
        sx += x;
        sy += y;
      }
  const double fraction = static_cast<double>(count) / (static_cast<double>(image.width) * image.height);
  const double cx = count ? sx / count / image.width : -1, cy = count ? sy / count / image.height : -1;
  std::printf("%s: %dx%d, foreground %.4f, centroid (%.3f, %.3f)\n", argv[2], image.width, image.height, fraction, cx, cy);
  bool ok = true;
  if (fraction < min_fraction) {
    std::printf("  FAIL: foreground fraction below %.4f\n", min_fraction);
    ok = false;
  }
  if (!(cx >= box[0] && cx <= box[2] && cy >= box[1] && cy <= box[3])) {
    std::printf("  FAIL: centroid outside [%.2f, %.2f] x [%.2f, %.2f]\n", box[0], box[2], box[1], box[3]);
    ok = false;
  }
  return ok ? 0 : 1;
}

int differ(int argc, char** argv) {
  if (argc < 5) return 2;
  const double min_fraction = std::atof(argv[2]);
  std::vector<Image> images(static_cast<std::size_t>(argc - 3));
  for (int i = 3; i < argc; ++i)
    if (!load(argv[i], images[static_cast<std::size_t>(i - 3)])) return 1;
  bool ok = true;
  for (std::size_t a = 0; a < images.size(); ++a)
    for (std::size_t b = a + 1; b < images.size(); ++b) {
      const Image &A = images[a], &B = images[b];
      if (A.width != B.width || A.height != B.height) {
        std::printf("FAIL: %s and %s differ in size\n", argv[a + 3], argv[b + 3]);
        ok = false;
        continue;
      }
      std::size_t changed = 0;
      for (int y = 0; y < A.height; ++y)
        for (int x = 0; x < A.width; ++x) changed += distance(A.at(x, y), B.at(x, y)) > 24;
      const double fraction = static_cast<double>(changed) / (static_cast<double>(A.width) * A.height);
      const bool pair_ok = fraction >= min_fraction;
      std::printf("%s vs %s: %.4f of the pixels differ%s\n", argv[a + 3], argv[b + 3], fraction, pair_ok ? "" : "  FAIL");
      ok = ok && pair_ok;
    }
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string command = argc > 1 ? argv[1] : "";
  int code = 2;
  if (command == "foreground") code = foreground(argc, argv);
  if (command == "differ") code = differ(argc, argv);
  if (code == 2) std::fprintf(stderr, "usage: viewer_png_check foreground IMAGE MIN X0 Y0 X1 Y1 | differ MIN IMAGE...\n");
  return code;
}
