// SMPL-family bodies (SMPL, SMPL+H, SMPL-X, MANO): smplx's lbs() as one pass per vertex.
//   v_shaped = v_template + shapedirs . coeffs            (coeffs: betas, then expression)
//   J        = J_regressor . v_shaped                     (done as J_regressor . v_template +
//                                                          (J_regressor . shapedirs) . coeffs)
//   v_posed  = v_shaped + posedirs . feature              (feature: R_j - I for j >= 1, row-major)
//   v        = sum_j w_vj A_j [v_posed, 1],  A_j = G_j with translation t_j - R_j J_j
// then + transl. docs/conventions.md, "Parametric bodies (SMPL)", is the contract.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace pyskin {

class SmplBody {
public:
    // Arrays row-major as the loader checked them (pyskin/smpl/loader.py): v_template (V, 3),
    // dirs (V, 3, C) (shape then expression components), posedirs (V, 3, 9 (J - 1)),
    // regressor (J, V), parents (J,) (parents[0] = -1, parents[j] < j), weights (V, J).
    // std::invalid_argument for parents out of order.
    SmplBody(std::size_t V, std::size_t J, std::size_t C, const double* v_template, const double* dirs,
             const double* posedirs, const double* regressor, const std::int64_t* parents, const double* weights);

    std::size_t num_vertices() const { return V_; }
    std::size_t num_joints() const { return J_; }
    std::size_t num_coefficients() const { return C_; }

    // N bodies: coeffs (N, C), pose (N, J, 3) axis-angle (radians), transl (N, 3) in;
    // vertices (N, V, 3) and joints (N, J, 3) out. Threaded over pose groups and vertex blocks
    // (threads <= 0: one per core); results do not depend on the thread count.
    void forward(std::size_t N, const double* coeffs, const double* pose, const double* transl, float* vertices,
                 float* joints, int threads) const;

    // The vector-Jacobian product of forward at (coeffs, pose, transl): grad_vertices (N, V, 3)
    // and grad_joints (N, J, 3) (nullptr: zeros) in; g_coeffs (N, C), g_pose (N, J, 3) and
    // g_transl (N, 3) out, analytic (smpl_vjp.cpp). Threaded over the poses.
    void vjp(std::size_t N, const double* coeffs, const double* pose, const double* transl,
             const float* grad_vertices, const float* grad_joints, double* g_coeffs, double* g_pose,
             double* g_transl, int threads) const;

private:
    // One pose's rest joints (J, 3) = J_regressor . v_shaped, local rotations (J, 3, 3) and
    // world transforms G_j (J, 3, 4), row-major, from its coefficients (C,) and pose (J, 3).
    void chain(const double* c, const double* pose, double* rest, double* rot, double* world) const;

    std::size_t V_, J_, C_, P_;
    std::size_t lanes_;                    // vertices per tile: widest_lanes() (16 where the AVX-512 build runs, else 8)
    std::size_t chunks_;
    std::vector<float> tiles_;             // per tile: template, then C + P directions, each 3 x lanes_ (x, y, z rows)
    std::vector<double> joint_template_;   // (J, 3)
    std::vector<double> joint_dirs_;       // (J, 3, C)
    std::vector<std::int32_t> parents_;
    std::vector<std::uint32_t> influence_start_;  // (V + 1): the nonzero weights of vertex v
    std::vector<std::int32_t> influence_joint_;
    std::vector<float> influence_weight_;
};

}  // namespace pyskin
