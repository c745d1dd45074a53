#include "skeleton.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/mat3x3.hpp>

#include "matrix_stack.h"
#include "text_reader.h"

namespace pyskin {

namespace {

glm::mat4 inverse_in_double(const glm::mat4& m) { return glm::mat4(glm::inverse(glm::dmat4(m))); }

bool all_finite(const glm::mat4& m) {
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            if (!std::isfinite(m[c][r])) return false;
    return true;
}

double largest_entry(const glm::dmat4& m) {
    double v = 0.0;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) v = std::max(v, std::abs(m[c][r]));
    return v;
}

}  // namespace

glm::mat4 euler_xyz(float rx, float ry, float rz) {
    const glm::mat4 I(1.0f);
    return glm::rotate(I, rx, glm::vec3(1, 0, 0)) * glm::rotate(I, ry, glm::vec3(0, 1, 0)) *
           glm::rotate(I, rz, glm::vec3(0, 0, 1));
}

Skeleton::Skeleton(std::vector<int> parents, std::vector<glm::mat4> rest_local, std::vector<glm::mat4> inverse_bind,
                   std::vector<int> columns)
    : parents_(std::move(parents)), rest_local_(std::move(rest_local)), columns_(std::move(columns)) {
    const std::size_t J = parents_.size();
    if (J == 0 || rest_local_.size() != J) throw std::invalid_argument("Skeleton: need one rest transform per joint");
    const bool own_columns = !columns_.empty();
    if (!own_columns)
        for (std::size_t j = 0; j < J; ++j) columns_.push_back(static_cast<int>(j));
    const std::size_t C = columns_.size();
    if (!inverse_bind.empty() && inverse_bind.size() != C)
        throw std::invalid_argument("Skeleton: need one inverse bind matrix per column");
    joint_columns_.assign(J, {});
    for (std::size_t c = 0; c < C; ++c) {
        if (columns_[c] < 0 || static_cast<std::size_t>(columns_[c]) >= J)
            throw std::invalid_argument("Skeleton: column " + std::to_string(c) + "'s joint is out of range");
        joint_columns_[columns_[c]].push_back(static_cast<int>(c));
        identity_columns_ = identity_columns_ && columns_[c] == static_cast<int>(c);
    }
    identity_columns_ = identity_columns_ && C == J;
    children_.assign(J, {});
    for (std::size_t j = 0; j < J; ++j) {
        if (parents_[j] == -1) {
            roots_.push_back(static_cast<int>(j));
            continue;
        }
        if (parents_[j] < 0 || static_cast<std::size_t>(parents_[j]) >= j)
            throw std::invalid_argument("Skeleton: parent of joint " + std::to_string(j) + " must be -1 or in [0, j)");
        children_[parents_[j]].push_back(static_cast<int>(j));
    }
    if (inverse_bind.empty()) {
        joint_to_world(rest_pose(), bind_j2w_);
        bind_w2j_.resize(J);
        for (std::size_t j = 0; j < J; ++j) bind_w2j_[j] = inverse_in_double(bind_j2w_[j]);
        column_w2j_.resize(C);
        for (std::size_t c = 0; c < C; ++c) column_w2j_[c] = bind_w2j_[columns_[c]];
    } else if (identity_columns_) {
        explicit_inverse_bind_ = true;
        bind_w2j_ = std::move(inverse_bind);
        bind_j2w_.resize(J);
        for (std::size_t j = 0; j < J; ++j) bind_j2w_[j] = inverse_in_double(bind_w2j_[j]);
        column_w2j_ = bind_w2j_;
    } else {  // each joint's bind: its first column's, else the rest pose's
        explicit_inverse_bind_ = true;
        column_w2j_ = std::move(inverse_bind);
        joint_to_world(rest_pose(), bind_j2w_);
        bind_w2j_.resize(J);
        for (std::size_t j = 0; j < J; ++j) {
            if (joint_columns_[j].empty()) {
                bind_w2j_[j] = inverse_in_double(bind_j2w_[j]);
            } else {
                bind_w2j_[j] = column_w2j_[joint_columns_[j].front()];
                bind_j2w_[j] = inverse_in_double(bind_w2j_[j]);
            }
        }
    }
}

glm::mat4 Skeleton::posed_local(const Pose& pose, std::size_t j) const {
    if (!pose.use_local.empty() && pose.use_local[j]) return pose.local[j];
    const glm::vec3& a = pose.rotations[j];
    return rest_local_[j] * euler_xyz(a.x, a.y, a.z);
}

void Skeleton::joint_to_world(const Pose& pose, std::vector<glm::mat4>& out) const {
    const std::size_t J = num_joints();
    if (pose.rotations.size() != J) throw std::invalid_argument("Skeleton: pose has the wrong number of joints");
    if (!pose.use_local.empty() && (pose.use_local.size() != J || pose.local.size() != J))
        throw std::invalid_argument("Skeleton: pose has the wrong number of local transforms");
    out.resize(J);
    // Iterative depth-first walk (a deep chain must not overflow the C++ stack).
    MatrixStack stack;
    std::vector<std::pair<int, std::size_t>> todo;  // (joint, next child to visit)
    auto enter = [&](int j) {
        glm::mat4 local = posed_local(pose, static_cast<std::size_t>(j));
        if (parents_[j] == -1) local[3] += glm::vec4(pose.root_translation, 0.0f);
        stack.push(local);
        out[j] = stack.top();
        todo.emplace_back(j, 0);
    };
    for (int root : roots_) {  // each tree of the forest from the base identity
        enter(root);
        while (!todo.empty()) {
            auto& [j, next] = todo.back();
            if (next < children_[j].size()) {
                int child = children_[j][next++];
                enter(child);
            } else {
                stack.pop();
                todo.pop_back();
            }
        }
    }
}

void Skeleton::skinning_matrices(const Pose& pose, std::vector<glm::mat4>& out) const {
    if (identity_columns_) {
        joint_to_world(pose, out);
        return skinning_matrices(out, out);
    }
    std::vector<glm::mat4> world;
    joint_to_world(pose, world);
    skinning_matrices(world, out);
}

void Skeleton::skinning_matrices(const std::vector<glm::mat4>& joint_to_world, std::vector<glm::mat4>& out) const {
    if (joint_to_world.size() != num_joints())
        throw std::invalid_argument("Skeleton: need one joint-to-world transform per joint");
    if (identity_columns_) {
        out.resize(joint_to_world.size());  // a no-op when out is joint_to_world
        for (std::size_t j = 0; j < out.size(); ++j) out[j] = joint_to_world[j] * column_w2j_[j];
        return;
    }
    if (&out == &joint_to_world) {  // the columns read the joints in any order: not in place
        const std::vector<glm::mat4> world = joint_to_world;
        return skinning_matrices(world, out);
    }
    out.resize(columns_.size());
    for (std::size_t c = 0; c < out.size(); ++c) out[c] = joint_to_world[columns_[c]] * column_w2j_[c];
}

RangeCheck Skeleton::check_range(const Pose& pose, const std::vector<glm::mat4>& T,
                                 const std::vector<glm::mat4>& M) const {
    RangeCheck out;
    // The value, again in double along the joint's chain: what float32 could not hold.
    auto chain_world = [&](std::size_t j) {
        glm::dmat4 w(1.0);
        std::vector<std::size_t> chain;
        for (long long k = static_cast<long long>(j); k >= 0; k = parents_[k]) chain.push_back(static_cast<std::size_t>(k));
        for (auto k = chain.rbegin(); k != chain.rend(); ++k) {
            glm::dmat4 local(posed_local(pose, *k));
            if (parents_[*k] == -1) local[3] += glm::dvec4(glm::dvec3(pose.root_translation), 0.0);
            w = w * local;
        }
        return w;
    };
    for (std::size_t j = 0; j < T.size(); ++j) {
        if (!all_finite(T[j])) {
            out.problem = RangeProblem::WorldOverflow;
            out.value = largest_entry(chain_world(j));
            out.joint = static_cast<long long>(j);
            return out;
        }
        for (int c : joint_columns_[j]) {
            if (all_finite(M[c])) {
                const double det = glm::determinant(glm::dmat3(glm::mat3(M[c])));
                if (det > 0.0) continue;  // the common case: two scans of 16 floats and a 3x3 determinant
                out.problem = RangeProblem::SkinningSingular;
                out.value = det;
            } else {
                out.problem = RangeProblem::SkinningOverflow;
                out.value = largest_entry(chain_world(j) * glm::dmat4(column_w2j_[c]));
            }
            out.joint = static_cast<long long>(j);
            return out;
        }
    }
    return out;
}

Skeleton load_skel(const std::string& path) {
    TextReader in(path);
    std::vector<int> parents;
    std::vector<glm::mat4> rest;
    std::size_t root_line = 0;
    while (in.next_line()) {
        const auto& t = in.tokens();
        if (t.size() != 4) in.fail("expected 4 values (x y z parent), got " + std::to_string(t.size()));
        const float x = in.to_float(t[0], "x"), y = in.to_float(t[1], "y"), z = in.to_float(t[2], "z");
        const long long parent = in.to_int(t[3], "the parent index");
        const long long j = static_cast<long long>(parents.size());
        if (parent == -1) {
            if (j != 0)
                in.fail(root_line ? "second root (parent -1) at joint " + std::to_string(j) + "; the root is joint 0, on line " + std::to_string(root_line)
                                  : "joint " + std::to_string(j) + " has parent -1, but the root must be the first joint");
            root_line = in.line_number();
        } else if (j == 0) {
            in.fail("the first joint must be the root (parent -1), got parent " + std::to_string(parent));
        } else if (parent < -1) {
            in.fail("parent " + std::to_string(parent) + " of joint " + std::to_string(j) + " is invalid (use -1 for the root)");
        } else if (parent >= j) {
            in.fail("parent " + std::to_string(parent) + " of joint " + std::to_string(j) + " must be smaller than " +
                    std::to_string(j) + " (parents come before their children)");
        }
        parents.push_back(static_cast<int>(parent));
        rest.push_back(glm::translate(glm::mat4(1.0f), glm::vec3(x, y, z)));
    }
    if (parents.empty()) in.fail_file("no joints in the file");
    return Skeleton(std::move(parents), std::move(rest));
}

}  // namespace pyskin
