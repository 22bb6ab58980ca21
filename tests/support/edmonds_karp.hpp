#pragma once
// Edmonds-Karp max-flow on a dense capacity matrix: the slow, obviously correct reference for BkMaxflow.

#include <cstddef>
#include <limits>
#include <queue>
#include <vector>

namespace gmopt::test {

template <class Cap>
struct DenseFlow {
  std::size_t n;                 ///< nodes 0..n-1, source n, sink n + 1
  std::vector<Cap> cap;          ///< (n + 2)^2 residual capacities
  explicit DenseFlow(std::size_t nodes) : n(nodes), cap((nodes + 2) * (nodes + 2), Cap(0)) {}
  Cap& at(std::size_t a, std::size_t b) { return cap[a * (n + 2) + b]; }

  Cap maxflow() {
    const std::size_t N = n + 2, s = n, t = n + 1;
    Cap total = Cap(0);
    for (;;) {
      std::vector<std::size_t> parent(N, N);
      parent[s] = s;
      std::queue<std::size_t> q;
      q.push(s);
      while (!q.empty() && parent[t] == N) {
        const std::size_t u = q.front();
        q.pop();
        for (std::size_t v = 0; v < N; ++v)
          if (parent[v] == N && at(u, v) > Cap(0)) {
            parent[v] = u;
            q.push(v);
          }
      }
      if (parent[t] == N) return total;
      Cap b = std::numeric_limits<Cap>::max();
      for (std::size_t v = t; v != s; v = parent[v]) b = std::min(b, at(parent[v], v));
      for (std::size_t v = t; v != s; v = parent[v]) {
        at(parent[v], v) -= b;
        at(v, parent[v]) += b;
      }
      total += b;
    }
  }

  /// Which nodes 0..n-1 the node `from` reaches through arcs with capacity left (reversed: which reach `from`).
  std::vector<bool> reachable(std::size_t from, bool reversed) {
    const std::size_t N = n + 2;
    std::vector<bool> seen(N, false);
    std::vector<std::size_t> todo{from};
    seen[from] = true;
    while (!todo.empty()) {
      const std::size_t u = todo.back();
      todo.pop_back();
      for (std::size_t v = 0; v < N; ++v)
        if (!seen[v] && (reversed ? at(v, u) : at(u, v)) > Cap(0)) {
          seen[v] = true;
          todo.push_back(v);
        }
    }
    seen.resize(n);
    return seen;
  }
};

}  // namespace gmopt::test
