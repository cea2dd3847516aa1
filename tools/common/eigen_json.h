// Eigen matrices and vectors as JSON arrays, for the tools' --json output.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace armenv::cli {

// (m (rows x cols)) => [[row 0], [row 1], ...]
inline nlohmann::json MatrixJson(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

// (v (n)) => [v0, v1, ...]
inline nlohmann::json VectorJson(const Eigen::VectorXd& v) {
  nlohmann::json out = nlohmann::json::array();
  for (int i = 0; i < v.size(); ++i) out.push_back(v(i));
  return out;
}

}  // namespace armenv::cli
