//! Low-level heuristics (thesis §3.4): each picks the next aMussel to collect from the
//! charging pool; Greedy Redeploy orders the return to original positions. Ties go to the
//! lower id, so every heuristic except Random is deterministic.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::geometry::Point;

/// A collection heuristic.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Heuristic {
    /// Nearest to the aPad (to the last pick-up).
    Greedy,
    /// Lowest battery.
    Cautious,
    /// Farthest from the cluster centroid.
    Rescue,
    /// Highest battery still in the pool.
    Rush,
    /// Uniformly random.
    Random,
}

impl Heuristic {
    /// Every heuristic, in the thesis' table order after Greedy.
    pub const ALL: [Heuristic; 5] = [
        Heuristic::Greedy,
        Heuristic::Cautious,
        Heuristic::Rescue,
        Heuristic::Rush,
        Heuristic::Random,
    ];

    /// Lower-case name used in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Heuristic::Greedy => "greedy",
            Heuristic::Cautious => "cautious",
            Heuristic::Rescue => "rescue",
            Heuristic::Rush => "rush",
            Heuristic::Random => "random-heuristic",
        }
    }
}

/// What a heuristic sees of a pool member.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// aMussel id.
    pub id: u32,
    /// Last known position, m.
    pub position: Point,
    /// State of charge in [0, 1].
    pub battery: f64,
}

/// Index in `pool` of the aMussel `heuristic` collects next, the aPad being at `from` in a
/// zone with centroid `centroid`; `None` for an empty pool.
pub fn pick(
    heuristic: Heuristic,
    from: Point,
    centroid: Point,
    pool: &[Candidate],
    rng: &mut impl Rng,
) -> Option<usize> {
    if pool.is_empty() {
        return None;
    }
    let best_by = |key: &dyn Fn(&Candidate) -> f64| {
        (0..pool.len()).min_by(|&a, &b| {
            key(&pool[a])
                .total_cmp(&key(&pool[b]))
                .then(pool[a].id.cmp(&pool[b].id))
        })
    };
    match heuristic {
        Heuristic::Greedy => best_by(&|c| c.position.distance_squared(from)),
        Heuristic::Cautious => best_by(&|c| c.battery),
        Heuristic::Rescue => best_by(&|c| -c.position.distance_squared(centroid)),
        Heuristic::Rush => best_by(&|c| -c.battery),
        Heuristic::Random => Some(rng.random_range(0..pool.len())),
    }
}

/// Ids of up to `count` aMussels collected by `heuristic`, each pick made from the position
/// of the previous one.
pub fn collection_route(
    heuristic: Heuristic,
    start: Point,
    centroid: Point,
    pool: &[Candidate],
    count: usize,
    rng: &mut impl Rng,
) -> Vec<u32> {
    let (mut left, mut at, mut route) = (pool.to_vec(), start, Vec::new());
    while route.len() < count {
        let Some(i) = pick(heuristic, at, centroid, &left, rng) else {
            break;
        };
        let c = left.remove(i);
        at = c.position;
        route.push(c.id);
    }
    route
}

/// Greedy Redeploy: from `start`, the nearest remaining original position next; returns ids.
pub fn greedy_redeploy(start: Point, homes: &[(u32, Point)]) -> Vec<u32> {
    let (mut left, mut at, mut order) = (homes.to_vec(), start, Vec::new());
    while let Some(i) = (0..left.len()).min_by(|&a, &b| {
        left[a]
            .1
            .distance_squared(at)
            .total_cmp(&left[b].1.distance_squared(at))
            .then(left[a].0.cmp(&left[b].0))
    }) {
        let (id, home) = left.remove(i);
        at = home;
        order.push(id);
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// aPad at the origin, centroid (10, 0).
    /// id 1: (1, 0)  battery 0.50 — nearest to the aPad
    /// id 2: (10, 1) battery 0.10 — lowest battery, nearest the centroid
    /// id 3: (30, 0) battery 0.70 — farthest from the centroid (20 m)
    /// id 4: (5, 5)  battery 0.79 — highest battery
    fn pool() -> Vec<Candidate> {
        [
            (1, 1.0, 0.0, 0.5),
            (2, 10.0, 1.0, 0.1),
            (3, 30.0, 0.0, 0.7),
            (4, 5.0, 5.0, 0.79),
        ]
        .map(|(id, x, y, battery)| Candidate {
            id,
            position: Point::new(x, y),
            battery,
        })
        .to_vec()
    }

    fn first(h: Heuristic) -> u32 {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        pool()[pick(
            h,
            Point::new(0.0, 0.0),
            Point::new(10.0, 0.0),
            &pool(),
            &mut rng,
        )
        .unwrap()]
        .id
    }

    #[test]
    fn each_heuristic_picks_its_amussel() {
        assert_eq!(first(Heuristic::Greedy), 1);
        assert_eq!(first(Heuristic::Cautious), 2);
        assert_eq!(first(Heuristic::Rescue), 3);
        assert_eq!(first(Heuristic::Rush), 4);
    }

    #[test]
    fn routes_chain_from_the_last_pick() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let (o, c) = (Point::new(0.0, 0.0), Point::new(10.0, 0.0));
        // Greedy: 1 at (1,0); then 4 at (5,5) (√41 ≈ 6.4 vs 2 at √82 ≈ 9.1); then 2; then 3.
        assert_eq!(
            collection_route(Heuristic::Greedy, o, c, &pool(), 4, &mut rng),
            vec![1, 4, 2, 3]
        );
        assert_eq!(
            collection_route(Heuristic::Cautious, o, c, &pool(), 3, &mut rng),
            vec![2, 1, 3]
        );
        assert_eq!(
            collection_route(Heuristic::Rush, o, c, &pool(), 2, &mut rng),
            vec![4, 3]
        );
        // Rescue: 3 (20 m), then 1 (9 m), then 4 (√50 ≈ 7.1 m), then 2 (1 m).
        assert_eq!(
            collection_route(Heuristic::Rescue, o, c, &pool(), 9, &mut rng),
            vec![3, 1, 4, 2]
        );
        let random = collection_route(Heuristic::Random, o, c, &pool(), 4, &mut rng);
        let mut sorted = random.clone();
        sorted.sort();
        assert_eq!(sorted, vec![1, 2, 3, 4]);
    }

    #[test]
    fn greedy_redeploy_returns_the_nearest_home_first() {
        let homes = [
            (7, Point::new(10.0, 0.0)),
            (8, Point::new(2.0, 0.0)),
            (9, Point::new(3.0, 0.0)),
        ];
        assert_eq!(greedy_redeploy(Point::new(0.0, 0.0), &homes), vec![8, 9, 7]);
        // From (12,0) the reverse holds, as the thesis notes for a Greedy collection.
        assert_eq!(
            greedy_redeploy(Point::new(12.0, 0.0), &homes),
            vec![7, 9, 8]
        );
    }
}
