// MatrixStack: the hierarchy walker of 6.837. Starts holding the identity; push(M) stores
// top * M; pop() removes the top but never the base identity; clear() goes back to it.
#pragma once
#include <cstddef>
#include <stdexcept>
#include <vector>

#include <glm/mat4x4.hpp>

namespace pyskin {

class MatrixStack {
public:
    MatrixStack() : stack_{glm::mat4(1.0f)} {}

    void push(const glm::mat4& m) { stack_.push_back(stack_.back() * m); }
    void pop() {
        if (stack_.size() <= 1) throw std::out_of_range("MatrixStack.pop: cannot pop the base identity");
        stack_.pop_back();
    }
    const glm::mat4& top() const { return stack_.back(); }
    void clear() { stack_.resize(1); stack_[0] = glm::mat4(1.0f); }
    // Number of matrices held, the base identity included.
    std::size_t size() const { return stack_.size(); }

private:
    std::vector<glm::mat4> stack_;
};

}  // namespace pyskin
