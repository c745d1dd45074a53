// Weights: per-vertex joint weights stored sparse (compressed rows: for vertex i, entries
// offsets[i]..offsets[i+1] of joints/weights). Zeros are dropped.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pyskin {

struct Weights {
    std::size_t num_joints = 0;
    std::vector<std::uint32_t> offsets{0};  // (V+1)
    std::vector<std::int32_t> joints;       // (nnz) ascending within a row
    std::vector<float> weights;             // (nnz) > 0

    std::size_t num_vertices() const { return offsets.size() - 1; }
    std::size_t max_influences() const;
    // (V, J) row-major, the root column included (always zero).
    void to_dense(float* out) const;
};

// What loading found out about the rows, for reports.
struct WeightStats {
    std::size_t rows_renormalised = 0;  // rows whose sum differed from 1 by more than 1e-6
    double max_row_error = 0.0;         // max |sum - 1| before normalisation
};

// Parses an .attach file: one line per vertex with exactly num_joints-1 weights (joints
// 1..J-1), kept as written (normalize_weights divides them). Each weight must be finite and
// >= 0 and each row must have a positive, finite sum. Throws ParseError.
Weights load_attach(const std::string& path, std::size_t num_joints, std::size_t num_vertices);

// Measures each weight row's sum and, with normalize, divides the row by it: the sum in
// double in the row's order, each weight times 1/sum in double, rounded to float once.
// Throws std::invalid_argument for a row whose sum is not positive and finite.
WeightStats normalize_weights(Weights& weights, bool normalize);

}  // namespace pyskin
