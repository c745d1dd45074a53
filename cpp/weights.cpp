#include "weights.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "text_reader.h"

namespace pyskin {

std::size_t Weights::max_influences() const {
    std::size_t best = 0;
    for (std::size_t i = 0; i + 1 < offsets.size(); ++i) best = std::max<std::size_t>(best, offsets[i + 1] - offsets[i]);
    return best;
}

void Weights::to_dense(float* out) const {
    const std::size_t V = num_vertices();
    std::fill(out, out + V * num_joints, 0.0f);
    for (std::size_t i = 0; i < V; ++i)
        for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k) out[i * num_joints + joints[k]] = weights[k];
}

Weights load_attach(const std::string& path, std::size_t num_joints, std::size_t num_vertices) {
    if (num_joints == 0) throw std::invalid_argument("load_attach: the skeleton has no joints");
    TextReader in(path);
    Weights w;
    w.num_joints = num_joints;
    w.offsets.reserve(num_vertices + 1);
    const std::size_t columns = num_joints - 1;
    std::vector<double> row(columns);
    while (in.next_line()) {
        const std::size_t r = w.num_vertices();
        if (r == num_vertices)
            in.fail("more rows than vertices: expected " + std::to_string(num_vertices) + " rows (one per vertex of the mesh)");
        const auto& t = in.tokens();
        if (t.size() != columns)
            in.fail("expected " + std::to_string(columns) + " weights (joints 1.." + std::to_string(columns) + "), got " +
                    std::to_string(t.size()));
        double sum = 0.0;
        for (std::size_t c = 0; c < columns; ++c) {
            const float x = in.to_float(t[c], "a weight");
            if (x < 0.0f) in.fail("negative weight " + TextReader::quote(t[c]) + " for joint " + std::to_string(c + 1));
            row[c] = x;
            sum += x;
        }
        if (!(sum > 0.0)) in.fail("all weights are zero (every vertex needs a positive weight)");
        if (!std::isfinite(sum)) in.fail("the weights' sum overflows");
        for (std::size_t c = 0; c < columns; ++c) {
            if (row[c] == 0.0) continue;
            w.joints.push_back(static_cast<std::int32_t>(c + 1));
            w.weights.push_back(static_cast<float>(row[c]));
        }
        if (w.joints.size() > UINT32_MAX) in.fail("too many weights");
        w.offsets.push_back(static_cast<std::uint32_t>(w.joints.size()));
    }
    if (w.num_vertices() != num_vertices)
        in.fail_file("expected " + std::to_string(num_vertices) + " rows (one per vertex of the mesh), got " +
                     std::to_string(w.num_vertices()));
    return w;
}

WeightStats normalize_weights(Weights& w, bool normalize) {
    WeightStats st;
    for (std::size_t i = 0; i + 1 < w.offsets.size(); ++i) {
        double sum = 0.0;
        for (std::uint32_t k = w.offsets[i]; k < w.offsets[i + 1]; ++k) sum += w.weights[k];
        if (!(sum > 0.0) || !std::isfinite(sum))
            throw std::invalid_argument("the weights of vertex " + std::to_string(i) + " do not have a positive, finite sum");
        const double err = std::fabs(sum - 1.0);
        st.max_row_error = std::max(st.max_row_error, err);
        if (!normalize) continue;
        if (err > 1e-6) ++st.rows_renormalised;
        const double scale = 1.0 / sum;
        for (std::uint32_t k = w.offsets[i]; k < w.offsets[i + 1]; ++k)
            w.weights[k] = static_cast<float>(static_cast<double>(w.weights[k]) * scale);
    }
    return st;
}

}  // namespace pyskin
