#pragma once
/// \file
/// Row-major Eigen aliases shared by every layer, so C-contiguous numpy arrays cross into C++
/// without a copy (`Eigen::Ref<const MatrixX3fR>` binds a (#V, 3) float32 array directly).

#include <Eigen/Core>
#include <cstdint>

namespace furrow {

using Index = std::int32_t;  ///< vertex, face and corner indices (meshes stay below 2^31 elements)

using MatrixX3fR = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;    ///< #N x 3 float32
using MatrixX2fR = Eigen::Matrix<float, Eigen::Dynamic, 2, Eigen::RowMajor>;    ///< #N x 2 float32
using MatrixX3dR = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;   ///< #N x 3 float64
using MatrixX2dR = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;   ///< #N x 2 float64
using MatrixXfR = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;  ///< rows x cols
using VectorXf = Eigen::VectorXf;
using VectorXd = Eigen::VectorXd;
using VectorXi = Eigen::Matrix<Index, Eigen::Dynamic, 1>;

using PositionsRef = Eigen::Ref<const MatrixX3fR>;  ///< a read-only #V x 3 float32 view

}  // namespace furrow
