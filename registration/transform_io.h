#pragma once
#include <filesystem>
#include <glm/glm.hpp>

namespace tvcast {

// An affine (rigid, similarity or affine) transform of physical LPS points, as a 4x4 matrix
// y = M * x (column vectors, glm layout). ITK's convention is kept: a registration's transform
// maps points of the fixed image's space to the moving image's space.

// Reads the first transform of an ITK transform file (.tfm, .txt, .h5, .mat); throws
// std::runtime_error naming the file when it cannot be read or is not a 3D affine transform.
glm::dmat4 readTransformFile(const std::filesystem::path& path);

// Writes `m` as an ITK AffineTransform<double, 3>; the format follows the file extension.
void writeTransformFile(const std::filesystem::path& path, const glm::dmat4& m);

}  // namespace tvcast
