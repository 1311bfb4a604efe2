#include "metrics/sceneflow.h"

#include <cmath>

#include "core/error.h"

namespace lt3d::metrics {

void SceneFlowOptions::Validate() const {
  LT3D_CHECK_INPUT(focal != 0 && std::isfinite(focal),
                   InvalidArgument,
                   "sceneflow: focal must be a non-zero number, got {}",
                   focal);
}

MetricMap SceneFlowResult::Values() const {
  return {{"EPE3D", epe3d},
          {"Acc3DS", acc3d_strict},
          {"Acc3DR", acc3d_relax},
          {"Outliers3D", outliers3d},
          {"EPE2D", epe2d},
          {"Acc2D", acc2d}};
}

nlohmann::json SceneFlowResult::ToJson() const { return MetricMapToJson(Values()); }

template <typename Real>
SceneFlowResult ComputeSceneFlow(const SceneFlowInput<Real>& in, const SceneFlowOptions& options) {
  options.Validate();
  const double f = -options.focal;
  auto project = [&](double x, double y, double z, double* u, double* v) {
    *u = (x * f + options.cx * z) / z;
    *v = (y * f + options.cy * z) / z;
  };
  double epe3d = 0, epe2d = 0;
  int64_t strict = 0, relax = 0, outliers = 0, acc2d = 0;
  for (int i = 0; i < in.num_points; ++i) {
    const Real* p = in.pc1 + 3 * i;
    const Real* fg = in.flow_gt + 3 * i;
    const Real* fp = in.flow_pred + 3 * i;
    const double ex = static_cast<double>(fg[0]) - fp[0];
    const double ey = static_cast<double>(fg[1]) - fp[1];
    const double ez = static_cast<double>(fg[2]) - fp[2];
    const double l2 = std::sqrt(ex * ex + ey * ey + ez * ez);
    const double gt_norm =
        std::sqrt(static_cast<double>(fg[0]) * fg[0] + static_cast<double>(fg[1]) * fg[1] +
                  static_cast<double>(fg[2]) * fg[2]);
    const double rel = l2 / (gt_norm + 1e-4);
    epe3d += l2;
    strict += l2 < 0.05 || rel < 0.05;
    relax += l2 < 0.1 || rel < 0.1;
    // Negated so that NaN counts as an outlier.
    outliers += !(l2 <= 0.3 && rel <= 0.1);

    double u1, v1, ug, vg, up, vp;
    project(p[0], p[1], p[2], &u1, &v1);
    project(static_cast<double>(p[0]) + fg[0],
            static_cast<double>(p[1]) + fg[1],
            static_cast<double>(p[2]) + fg[2],
            &ug,
            &vg);
    project(static_cast<double>(p[0]) + fp[0],
            static_cast<double>(p[1]) + fp[1],
            static_cast<double>(p[2]) + fp[2],
            &up,
            &vp);
    const double flow_gt_u = ug - u1, flow_gt_v = vg - v1;
    const double du = flow_gt_u - (up - u1), dv = flow_gt_v - (vp - v1);
    const double e2 = std::sqrt(du * du + dv * dv);
    const double flow_gt_norm = std::sqrt(flow_gt_u * flow_gt_u + flow_gt_v * flow_gt_v);
    epe2d += e2;
    acc2d += e2 < 3.0 || e2 / (flow_gt_norm + 1e-5) < 0.05;
  }
  const double n = in.num_points;
  SceneFlowResult r;
  r.epe3d = Ratio(epe3d, n);
  r.acc3d_strict = Ratio(static_cast<double>(strict), n);
  r.acc3d_relax = Ratio(static_cast<double>(relax), n);
  r.outliers3d = Ratio(static_cast<double>(outliers), n);
  r.epe2d = Ratio(epe2d, n);
  r.acc2d = Ratio(static_cast<double>(acc2d), n);
  return r;
}

template SceneFlowResult ComputeSceneFlow(const SceneFlowInput<float>&, const SceneFlowOptions&);
template SceneFlowResult ComputeSceneFlow(const SceneFlowInput<double>&, const SceneFlowOptions&);

}  // namespace lt3d::metrics
