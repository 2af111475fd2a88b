//! k-means clustering (thesis §3.3.2) with k-means++ seeding and seeded restarts, keeping
//! the run with the lowest total SSE (eq. 3.6).

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::PlannerError;
use crate::geometry::Point;

/// k-means parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KMeansParams {
    /// Independent k-means++ restarts; the lowest-SSE one wins. Default 8.
    pub restarts: usize,
    /// Lloyd iterations per restart at most (it stops early once labels are stable). Default 50.
    pub max_iterations: usize,
}

impl Default for KMeansParams {
    fn default() -> Self {
        Self {
            restarts: 8,
            max_iterations: 50,
        }
    }
}

/// A partition of points into clusters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Clustering {
    /// Cluster centroids, m.
    pub centroids: Vec<Point>,
    /// Cluster index of every input point.
    pub labels: Vec<usize>,
    /// SSE of every cluster (eq. 3.6), m².
    pub sse: Vec<f64>,
}

impl Clustering {
    /// Sum of the per-cluster SSE, m².
    pub fn total_sse(&self) -> f64 {
        self.sse.iter().sum()
    }

    /// Indices of the points in cluster `j`, ascending.
    pub fn members(&self, j: usize) -> Vec<usize> {
        (0..self.labels.len())
            .filter(|&i| self.labels[i] == j)
            .collect()
    }
}

/// Clusters `points` into `k` groups.
pub fn kmeans(
    points: &[Point],
    k: usize,
    params: &KMeansParams,
    rng: &mut impl Rng,
) -> Result<Clustering, PlannerError> {
    if k == 0 || k > points.len() {
        return Err(PlannerError::ClusterCount {
            k,
            points: points.len(),
        });
    }
    let mut best: Option<Clustering> = None;
    for _ in 0..params.restarts.max(1) {
        let run = lloyd(
            points,
            seed_plus_plus(points, k, rng),
            params.max_iterations,
        );
        if best
            .as_ref()
            .is_none_or(|b| run.total_sse() < b.total_sse())
        {
            best = Some(run);
        }
    }
    // restarts >= 1, so `best` is set.
    best.ok_or(PlannerError::ClusterCount {
        k,
        points: points.len(),
    })
}

/// k-means++: the first centre uniformly, each next one with probability ∝ D².
fn seed_plus_plus(points: &[Point], k: usize, rng: &mut impl Rng) -> Vec<Point> {
    let mut centres = vec![points[rng.random_range(0..points.len())]];
    let mut d2: Vec<f64> = points
        .iter()
        .map(|p| p.distance_squared(centres[0]))
        .collect();
    while centres.len() < k {
        let total: f64 = d2.iter().sum();
        let next = if total > 0.0 {
            let mut r = rng.random::<f64>() * total;
            d2.iter()
                .position(|&d| {
                    r -= d;
                    r < 0.0
                })
                .unwrap_or(points.len() - 1)
        } else {
            rng.random_range(0..points.len())
        };
        centres.push(points[next]);
        for (d, p) in d2.iter_mut().zip(points) {
            *d = d.min(p.distance_squared(points[next]));
        }
    }
    centres
}

fn nearest(p: Point, centres: &[Point]) -> usize {
    let mut best = (0, f64::INFINITY);
    for (j, c) in centres.iter().enumerate() {
        let d = p.distance_squared(*c);
        if d < best.1 {
            best = (j, d);
        }
    }
    best.0
}

fn lloyd(points: &[Point], mut centroids: Vec<Point>, max_iterations: usize) -> Clustering {
    let k = centroids.len();
    let mut labels: Vec<usize> = points.iter().map(|p| nearest(*p, &centroids)).collect();
    for _ in 0..max_iterations {
        let mut sums = vec![(0.0, 0.0, 0usize); k];
        for (p, &l) in points.iter().zip(&labels) {
            sums[l].0 += p.x;
            sums[l].1 += p.y;
            sums[l].2 += 1;
        }
        for (j, &(sx, sy, n)) in sums.iter().enumerate() {
            if n > 0 {
                centroids[j] = Point::new(sx / n as f64, sy / n as f64);
            } else {
                // Empty cluster: move it onto the point farthest from its own centroid.
                let far = (0..points.len())
                    .max_by(|&a, &b| {
                        let da = points[a].distance_squared(centroids[labels[a]]);
                        let db = points[b].distance_squared(centroids[labels[b]]);
                        da.total_cmp(&db)
                    })
                    .unwrap_or(0);
                centroids[j] = points[far];
                labels[far] = j;
            }
        }
        let next: Vec<usize> = points.iter().map(|p| nearest(*p, &centroids)).collect();
        if next == labels {
            break;
        }
        labels = next;
    }
    let mut sse = vec![0.0; k];
    for (p, &l) in points.iter().zip(&labels) {
        sse[l] += p.distance_squared(centroids[l]);
    }
    Clustering {
        centroids,
        labels,
        sse,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn separable_clusters_are_found_with_their_sse() {
        // Three tight squares of side 2 m around (0,0), (100,0), (0,100): SSE 4·2 = 8 m² each.
        let mut points = Vec::new();
        for (cx, cy) in [(0.0, 0.0), (100.0, 0.0), (0.0, 100.0)] {
            for (dx, dy) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
                points.push(Point::new(cx + dx, cy + dy));
            }
        }
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let c = kmeans(&points, 3, &KMeansParams::default(), &mut rng).unwrap();
        for group in points.chunks(4).enumerate().map(|(g, _)| g) {
            let label = c.labels[group * 4];
            assert!(
                c.labels[group * 4..group * 4 + 4]
                    .iter()
                    .all(|&l| l == label)
            );
            assert!((c.sse[label] - 8.0).abs() < 1e-9);
        }
        let mut centres: Vec<(i64, i64)> = c
            .centroids
            .iter()
            .map(|p| (p.x.round() as i64, p.y.round() as i64))
            .collect();
        centres.sort();
        assert_eq!(centres, vec![(0, 0), (0, 100), (100, 0)]);
        assert!((c.total_sse() - 24.0).abs() < 1e-9);
    }

    #[test]
    fn impossible_cluster_counts_are_errors() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let p = [Point::new(0.0, 0.0)];
        assert!(kmeans(&p, 2, &KMeansParams::default(), &mut rng).is_err());
        assert!(kmeans(&p, 0, &KMeansParams::default(), &mut rng).is_err());
    }
}
