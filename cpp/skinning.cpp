// Scheduling of the skinning kernels (kernels.h) over threads (parallel.h).
#include "skinning.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <stdexcept>

#include "cpu_features.h"
#include "kernels.h"
#include "parallel.h"

namespace pyskin {

Method parse_method(const std::string& name) {
    if (name == "lbs") return Method::LBS;
    if (name == "dqs") return Method::DQS;
    throw std::invalid_argument("unknown skinning method '" + name + "' (use 'lbs' or 'dqs')");
}

namespace {

// From this many poses a batch puts poses in the lanes: below a full block of eight, lanes
// would compute padding, and pose by pose over joint tiles is faster (Model1 N = 4 LBS on one
// thread: 0.32 ms in the lanes, 0.16 ms pose by pose).
constexpr std::size_t kMinPoseLanes = 8;

// Work is handed to other threads only when it is large enough to pay for the hand-off (a
// worker takes tens of microseconds to wake on a VM, longer when its core is busy). Work is
// counted in LBS influences: a vertex-pose with k influences counts k for LBS and 3k for DQS,
// which costs about three times as much (Model1, one pose on one thread: 41 and 136 us).
// Below kDefaultMinParallelWork a call runs on the calling thread alone. Measured on an
// Intel Xeon with 2 vCPUs: back to back, while the worker still spins from the last call,
// two threads gain 1.3-1.5x from ~45k (Model1 one pose: LBS 75k, 44 -> 31 us); but with
// anything between calls (a user's loop) the worker has gone to sleep, and waking it costs
// tens of microseconds, so the same LBS pose took 0.060 ms pooled against 0.053 ms inline.
// 100k keeps that one inline and splits Model1's DQS pose (225k, 130 -> 80 us). Beside
// other work the idle-core rule (threads_for) keeps a call inline whatever its size.
// `python -m benchmarks --only threads` measures both again on the machine at hand;
// PYSKIN_MIN_PARALLEL_WORK overrides the cut-off (read once) for such measurements.
constexpr std::size_t kDefaultMinParallelWork = 100000;
// Items the work is cut into per thread, at least: threads take them one at a time, so a
// thread that starts late (its core busy) leaves its share to the others.
constexpr std::size_t kItemsPerThread = 8;

std::size_t min_parallel_work() {
    static const std::size_t value = [] {
        const char* v = std::getenv("PYSKIN_MIN_PARALLEL_WORK");
        char* end = nullptr;
        const unsigned long long n = v ? std::strtoull(v, &end, 10) : 0;
        return v && end != v && *end == '\0' ? static_cast<std::size_t>(n) : kDefaultMinParallelWork;
    }();
    return value;
}

// Threads worth using for `influences` vertex-influences of work: one below the cut-off,
// else as many as asked for that have an idle core (parallel.h, idle_cores).
int threads_for(Method method, std::size_t influences, int threads) {
    const std::size_t work = method == Method::DQS ? 3 * influences : influences;
    if (work < min_parallel_work()) return 1;
    return std::min(resolve_threads(threads), 1 + idle_cores());
}

// One pose is cut into shares that any thread takes: for DQS the vertex blocks, for LBS the
// groups of joint tiles (BlendLayout::kTileGroupVertices). Each share writes vertices no other
// share writes, in cache lines of its own: a group's tiles write all over its range, so two
// threads in one group would fight over its lines (Model1 cut into equal runs of tiles: two
// threads 0.7x one).
std::size_t num_shares(Method method, const BlendLayout& layout) {
    return (method == Method::LBS ? layout.tile_group.size() : layout.block.size()) - 1;
}

// Shares [begin, end) of one pose into out_positions/out_normals (V, 3); out_normals may be null.
void skin_shares(Method method, const BlendLayout& layout, const JointBlend& blend, std::size_t begin,
                 std::size_t end, float* out_positions, float* out_normals) {
    if (method == Method::LBS)
        return lbs_tiles(layout, blend, layout.tile_group[begin], layout.tile_group[end], out_positions, out_normals);
    if (!blend.stretch.empty()) {  // lane 0 of the pose in all eight lanes (JointBlend::stretched_lanes)
        LaneOutputs out;
        out.lanes = 1;
        out.positions[0] = out_positions;
        out.normals[0] = out_normals;
        out.with_normals = out_normals != nullptr;
        return dqs_stretched_pose_block(layout, *blend.stretched_lanes, begin, end, out);
    }
    dqs_chunks(layout, blend, layout.block[begin], layout.block[end], out_positions, out_normals);
}

}  // namespace

void skin(Method method, const BlendLayout& layout, const JointBlend& blend, float* out_positions, float* out_normals,
          int threads) {
    const int t = threads_for(method, layout.influences.size(), threads);
    run_parallel(num_shares(method, layout), t, [&](std::size_t b, int) {
        skin_shares(method, layout, blend, b, b + 1, out_positions, out_normals);
    });
}

namespace {

void skin_batch_of(Method method, const Skeleton& skeleton, const BlendLayout& layout, const float* poses,
                   std::size_t num_poses, const glm::vec3& root_translation, float* out, float* out_normals,
                   int threads, PoseKind kind) {
    const std::size_t J = skeleton.num_joints();
    const std::size_t V = layout.num_vertices;
    const std::size_t B = layout.block.size() - 1;
    const std::size_t stride = kind == PoseKind::EulerAngles ? J * 3 : J * 16;
    for (std::size_t i = 0; i < num_poses * stride; ++i)
        if (!std::isfinite(poses[i]))
            throw std::invalid_argument("pose " + std::to_string(i / stride) + ", joint " +
                                        std::to_string(i % stride / (stride / J)) +
                                        (kind == PoseKind::EulerAngles ? ": rotation angles must be finite"
                                                                       : ": local transforms must be finite"));
    const int t = threads_for(method, num_poses * layout.influences.size(), threads);
    constexpr std::size_t kNone = static_cast<std::size_t>(-1);
    // What a thread keeps between its items: the pose (or block of poses) it last prepared.
    struct Scratch {
        Pose pose;
        std::vector<glm::mat4> world, mats;
        JointBlend blend;
        PoseBlock block;
        std::size_t prepared = kNone;
        bool ok = true;  // the prepared pose passed check_range
    };
    std::unique_ptr<Scratch[]> scratch(new Scratch[static_cast<std::size_t>(t)]);
    RangeCheck failure;  // the first pose float32 cannot hold, if any
    std::mutex failure_mutex;
    auto prepare = [&](std::size_t n, Scratch& s, bool with_lanes) {
        const float* p = poses + n * stride;
        s.pose.rotations.assign(J, glm::vec3(0.0f));
        s.pose.root_translation = root_translation;
        if (kind == PoseKind::EulerAngles) {
            for (std::size_t j = 0; j < J; ++j) s.pose.rotations[j] = glm::vec3(p[3 * j], p[3 * j + 1], p[3 * j + 2]);
        } else {
            s.pose.local.resize(J);
            s.pose.use_local.assign(J, 1);
            for (std::size_t j = 0; j < J; ++j)  // row-major (J, 4, 4) -> glm's columns
                for (int r = 0; r < 4; ++r)
                    for (int c = 0; c < 4; ++c) s.pose.local[j][c][r] = p[16 * j + 4 * r + c];
        }
        skeleton.joint_to_world(s.pose, s.world);
        skeleton.skinning_matrices(s.world, s.mats);
        RangeCheck c = skeleton.check_range(s.pose, s.world, s.mats);
        if (c.joint >= 0) {  // float32 cannot hold this pose: kept if it is the first such, and not skinned
            c.pose = static_cast<long long>(n);
            std::lock_guard<std::mutex> lock(failure_mutex);
            if (failure.pose < 0 || c.pose < failure.pose) failure = c;
            return false;
        }
        prepare_blend(method, s.mats, s.blend, with_lanes);
        return true;
    };
    auto rethrow = [&] {
        if (failure.pose >= 0) throw RangeError(failure);
    };
    // Pose by pose, each cut into shares (skin_shares): items are (pose, share) for the poses
    // first[0 .. count) (or 0 .. count when first is null).
    const std::size_t S = num_shares(method, layout);
    auto pose_by_pose = [&](const std::size_t* first, std::size_t count) {
        for (std::size_t k = 0; k < static_cast<std::size_t>(t); ++k) scratch[k].prepared = kNone;
        run_parallel(count * S, t, [&](std::size_t item, int slot) {
            Scratch& s = scratch[static_cast<std::size_t>(slot)];
            const std::size_t n = first ? first[item / S] : item / S, b = item % S;
            if (s.prepared != n) s.ok = prepare(n, s, true), s.prepared = n;
            if (!s.ok) return;
            skin_shares(method, layout, s.blend, b, b + 1, out + n * V * 3,
                        out_normals ? out_normals + n * V * 3 : nullptr);
        });
    };
    if (V == 0) {  // nothing to skin (a skeleton only), but the poses are checked all the same
        for (std::size_t n = 0; n < num_poses; ++n) prepare(n, scratch[0], false);
        return rethrow();
    }
    if (num_poses < kMinPoseLanes) {
        pose_by_pose(nullptr, num_poses);
        return rethrow();
    }
    // Blocks of W poses in the lanes (8, or 16 with the AVX-512 build). Items are (pose block,
    // segment of vertex blocks): one segment per pose block when there are enough of those,
    // else as many as give every thread kItemsPerThread items.
    const std::size_t W = widest_lanes();
    const std::size_t blocks = (num_poses + W - 1) / W;
    const std::size_t want = kItemsPerThread * static_cast<std::size_t>(t);
    const std::size_t segments = t == 1 ? 1 : std::min(B, (want + blocks - 1) / blocks);
    // DQS: a block whose poses are all rigid or all stretched runs in the lanes with the kernel
    // its single poses take; a block that mixes them is skipped here (every thread that
    // prepares it sees the same) and its poses are skinned pose by pose afterwards.
    std::unique_ptr<std::atomic<unsigned char>[]> mixed(new std::atomic<unsigned char>[blocks]);
    for (std::size_t nb = 0; nb < blocks; ++nb) mixed[nb].store(0, std::memory_order_relaxed);
    std::unique_ptr<bool[]> skip(new bool[static_cast<std::size_t>(t)]());
    std::unique_ptr<bool[]> stretched_lanes(new bool[static_cast<std::size_t>(t)]());
    run_parallel(blocks * segments, t, [&](std::size_t item, int slot) {
        Scratch& s = scratch[static_cast<std::size_t>(slot)];
        const std::size_t nb = item / segments, seg = item % segments;
        const std::size_t first = nb * W;
        const std::size_t lanes = std::min(W, num_poses - first);
        if (s.prepared == kNone) s.block.resize(method, skeleton.num_columns(), W);
        bool& skip_block = skip[static_cast<std::size_t>(slot)];
        bool& stretched_block = stretched_lanes[static_cast<std::size_t>(slot)];
        if (s.prepared != nb) {
            skip_block = false;
            bool ok = true;
            for (std::size_t p = 0; p < W && !skip_block && ok; ++p) {
                ok = prepare(first + std::min(p, lanes - 1), s, false);  // padding repeats a pose
                if (!ok) break;
                const bool lane_stretched = !s.blend.stretch.empty();
                if (p == 0) stretched_block = lane_stretched;
                skip_block = lane_stretched != stretched_block;
                s.block.set_lane(method, p, s.blend);
            }
            s.prepared = nb;
            s.ok = ok;
            if (skip_block && ok) mixed[nb].store(1, std::memory_order_relaxed);
        }
        if (skip_block || !s.ok) return;
        LaneOutputs o;
        o.lanes = lanes;
        o.with_normals = out_normals != nullptr;
        for (std::size_t p = 0; p < lanes; ++p) {
            o.positions[p] = out + (first + p) * V * 3;
            o.normals[p] = out_normals ? out_normals + (first + p) * V * 3 : nullptr;
        }
        const std::size_t b0 = B * seg / segments, b1 = B * (seg + 1) / segments;
        if (method == Method::LBS)
            lbs_pose_block(layout, s.block, b0, b1, o);
        else if (stretched_block)
            dqs_stretched_pose_block(layout, s.block, b0, b1, o);
        else
            dqs_pose_block(layout, s.block, b0, b1, o);
    });
    std::vector<std::size_t> rest;  // the poses of the skipped blocks
    for (std::size_t nb = 0; nb < blocks; ++nb)
        if (mixed[nb].load(std::memory_order_relaxed))
            for (std::size_t n = nb * W; n < std::min(num_poses, (nb + 1) * W); ++n) rest.push_back(n);
    if (!rest.empty()) pose_by_pose(rest.data(), rest.size());
    rethrow();
}

}  // namespace

void skin_batch(Method method, const Skeleton& skeleton, const BlendLayout& layout, const float* poses,
                std::size_t num_poses, const glm::vec3& root_translation, float* out, float* out_normals, int threads,
                PoseKind kind, const MorphTargets* morphs, const float* morph_weights) {
    const std::size_t K = morphs ? morphs->num_targets() : 0;
    bool morphed = false;
    if (morph_weights)
        for (std::size_t i = 0; i < num_poses * K; ++i) {
            if (!std::isfinite(morph_weights[i]))
                throw std::invalid_argument("pose " + std::to_string(i / K) + ": morph weight " +
                                            std::to_string(i % K) + " must be finite");
            morphed = morphed || morph_weights[i] != 0.0f;
        }
    if (!morphed)
        return skin_batch_of(method, skeleton, layout, poses, num_poses, root_translation, out, out_normals, threads,
                             kind);
    const std::size_t J = skeleton.num_joints(), V = layout.num_vertices;
    const std::size_t stride = kind == PoseKind::EulerAngles ? J * 3 : J * 16;
    for (std::size_t i = 0; i < num_poses * stride; ++i)  // every pose checked before anything is written
        if (!std::isfinite(poses[i]))
            throw std::invalid_argument("pose " + std::to_string(i / stride) + ", joint " +
                                        std::to_string(i % stride / (stride / J)) +
                                        (kind == PoseKind::EulerAngles ? ": rotation angles must be finite"
                                                                       : ": local transforms must be finite"));
    // Pose by pose: a pose's result does not depend on the path taken (skinning.h), so this
    // gives the bits of the batch paths. The morphed copy is made once and then only the
    // entries of the targets active in the last row or this one are written again.
    BlendLayout work;
    const float* last = nullptr;
    RangeCheck failure;
    for (std::size_t n = 0; n < num_poses; ++n) {
        const float* row = morph_weights + n * K;
        const BlendLayout* L = &layout;
        if (any_weight(row, K)) {
            if (!last) work = layout;
            if (!morph_layout(layout, *morphs, last, row, work))  // the poses before are written
                throw std::invalid_argument("pose " + std::to_string(n) +
                                            ": the morph weights move a vertex or normal beyond float32's range");
            last = row;
            L = &work;
        }
        try {
            skin_batch_of(method, skeleton, *L, poses + n * stride, 1, root_translation, out + n * V * 3,
                          out_normals ? out_normals + n * V * 3 : nullptr, threads, kind);
        } catch (const RangeError& e) {  // kept if it is the first, as the batch paths keep it
            if (failure.pose < 0) failure = e.check, failure.pose = static_cast<long long>(n);
        }
    }
    if (failure.pose >= 0) throw RangeError(failure);
}

}  // namespace pyskin
