"""An exact maximum-weight assignment solver for checking auction results: the Hungarian
algorithm (shortest augmenting paths with potentials, O(size^3)), sharing no code with the
auction. Robots are rows, tasks columns; the matrix is padded with zeros to a square, which is
the auction's problem (a padded robot or task is worth 0 to everyone)."""


def hungarian_max(a):
    """Maximum-weight assignment of the zero-padded square of a (rows n, columns m)."""
    n, m = len(a), len(a[0])
    size = max(n, m)
    w = [[(a[i][j] if i < n and j < m else 0) for j in range(size)] for i in range(size)]
    inf = float("inf")
    u, v, p, way = [0] * (size + 1), [0] * (size + 1), [0] * (size + 1), [0] * (size + 1)
    for i in range(1, size + 1):
        p[0], j0 = i, 0
        minv, used = [inf] * (size + 1), [False] * (size + 1)
        while True:
            used[j0] = True
            i0, delta, j1 = p[j0], inf, 0
            for j in range(1, size + 1):
                if not used[j]:
                    cur = -w[i0 - 1][j - 1] - u[i0] - v[j]
                    if cur < minv[j]:
                        minv[j], way[j] = cur, j0
                    if minv[j] < delta:
                        delta, j1 = minv[j], j
            for j in range(size + 1):
                if used[j]:
                    u[p[j]] += delta
                    v[j] -= delta
                else:
                    minv[j] -= delta
            j0 = j1
            if p[j0] == 0:
                break
        while True:
            j1 = way[j0]
            p[j0] = p[j1]
            j0 = j1
            if j0 == 0:
                break
    return sum(w[p[j] - 1][j - 1] for j in range(1, size + 1))
