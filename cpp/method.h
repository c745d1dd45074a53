// The two skinning methods: linear blend skinning (the SSD of 6.837) and dual quaternion
// skinning (Kavan et al. 2008).
#pragma once
#include <string>

namespace pyskin {

enum class Method { LBS, DQS };

Method parse_method(const std::string& name);  // "lbs" or "dqs"; std::invalid_argument otherwise

}  // namespace pyskin
