// Gauss-Legendre rules on [0, 1] with n = 2, 3, 4 points (exact to degree 2n - 1): the counts'
// quadratures (cell_summary.cpp, adaptive_count.cpp, tau_pieces.cpp) take their points from here.
#pragma once

namespace tessera {

struct GaussRule {
  int n;
  double x[4], w[4];
};

inline constexpr GaussRule kGauss2{2, {0.21132486540518711775, 0.78867513459481288225}, {0.5, 0.5}};
inline constexpr GaussRule kGauss3{
    3, {0.11270166537925831148, 0.5, 0.88729833462074168852}, {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0}};
inline constexpr GaussRule kGauss4{
    4,
    {0.06943184420297371239, 0.33000947820757186760, 0.66999052179242813240, 0.93056815579702628761},
    {0.17392742256872692869, 0.32607257743127307131, 0.32607257743127307131, 0.17392742256872692869}};

}  // namespace tessera
