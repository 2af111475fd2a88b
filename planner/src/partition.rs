//! The combined approach (thesis §3.3.3): k-means splits the aMussels into one patrol zone
//! per aPad, then every aPad assigns aPads to zones by differential evolution with its own
//! seed, and consensus (§3.2, option 3) picks the lowest-cost assignment.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::PlannerError;
use crate::consensus::{Proposal, agree, decode_payload, encode_payload};
use crate::de::{RoutingProblem, Target, Vehicle, decode, optimise, sse_weights};
use crate::geometry::Point;
use crate::kmeans::{Clustering, kmeans};
use crate::scenario::PlannerScenario;

/// Seeded random stream `stream` of the mission seeded by `seed`.
pub fn stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// Stream ids; each aPad adds its index to the per-aPad bases.
pub mod streams {
    /// Start state: positions and batteries.
    pub const START: u64 = 0;
    /// k-means.
    pub const KMEANS: u64 = 1;
    /// DE of aPad p: `DE + p`.
    pub const DE: u64 = 1_000;
    /// Selector of zone z: `SELECTOR + z`.
    pub const SELECTOR: u64 = 2_000;
    /// Random heuristic and DE of zone z's mission planner: `ZONE + z`.
    pub const ZONE: u64 = 3_000;
    /// Bootstrap resampling.
    pub const BOOTSTRAP: u64 = 4_000;
    /// Paired bootstrap resampling (differences to roulette).
    pub const PAIRED_BOOTSTRAP: u64 = 4_001;
    /// aMussel drift in zone z of the discrete-event model: `DRIFT + z`.
    pub const DRIFT: u64 = 5_000;
}

/// Patrol zones and how they were agreed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Partition {
    /// k-means result over the aMussels' home positions.
    pub clustering: Clustering,
    /// Zone (cluster index) of every aPad.
    pub zone_of_apad: Vec<usize>,
    /// Every aPad's payload, as broadcast.
    pub payloads: Vec<String>,
    /// The aPad whose proposal was adopted.
    pub adopted_from: u32,
}

/// Partitions `homes` (batteries `batteries`) among the scenario's aPads.
pub fn partition(
    s: &PlannerScenario,
    homes: &[Point],
    batteries: &[f64],
    seed: u64,
) -> Result<Partition, PlannerError> {
    let k = s.fleet.apads.len();
    let clustering = kmeans(
        homes,
        k,
        &s.method.kmeans,
        &mut stream(seed, streams::KMEANS),
    )?;
    let targets = (0..k)
        .map(|j| {
            let (k_move, k_charge) = sse_weights(clustering.sse[j]);
            let demand = clustering
                .members(j)
                .iter()
                .map(|&i| 1.0 - batteries[i])
                .sum();
            Target {
                id: j as u32 + 1,
                position: clustering.centroids[j],
                demand,
                k_move,
                k_charge,
            }
        })
        .collect();
    let problem = RoutingProblem {
        vehicles: s
            .fleet
            .apads
            .iter()
            .map(|&position| Vehicle {
                position,
                speed_m_s: s.fleet.apad_speed_m_s,
                range_m: s.fleet.apad_range_m,
            })
            .collect(),
        targets,
        capacity: 1,
        k_idle: s.method.k_idle,
        current_m_s: s.world.current_m_s,
        penalty: s.method.penalty,
    };
    let mut payloads = Vec::with_capacity(k);
    let mut proposals = Vec::with_capacity(k);
    for p in 0..k {
        let found = optimise(
            &problem,
            &s.method.de,
            &mut stream(seed, streams::DE + p as u64),
        )?;
        let sent = Proposal {
            apad: p as u32 + 1,
            solution: found.vector,
            cost: found.cost.total,
            reported_at_s: found.generations as f64 * s.method.de_generation_s,
        };
        let payload = encode_payload(&sent);
        proposals.push(decode_payload(&payload, sent.reported_at_s)?);
        payloads.push(payload);
    }
    let adopted =
        agree(&proposals, s.method.consensus_timeout_s).ok_or(PlannerError::NoVehicles)?;
    let routes = decode(&adopted.solution, k)?;
    // DE minimised a cost with capacity 1 and every zone covered; an aPad left without a
    // zone (only possible if penalties lost) takes the nearest uncovered one.
    let mut zone_of_apad: Vec<Option<usize>> = routes
        .iter()
        .map(|r| r.first().map(|&id| id as usize - 1))
        .collect();
    for p in 0..k {
        if zone_of_apad[p].is_none() {
            let free = (0..k)
                .filter(|z| !zone_of_apad.contains(&Some(*z)))
                .min_by(|&a, &b| {
                    let d = |z: usize| s.fleet.apads[p].distance(clustering.centroids[z]);
                    d(a).total_cmp(&d(b))
                });
            zone_of_apad[p] = free;
        }
    }
    Ok(Partition {
        zone_of_apad: zone_of_apad.into_iter().map(|z| z.unwrap_or(0)).collect(),
        payloads,
        adopted_from: adopted.apad,
        clustering,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_apad_takes_the_zone_next_to_it() {
        let mut s = PlannerScenario::default();
        s.fleet.apads = vec![Point::new(100.0, 0.0), Point::new(0.0, 0.0)];
        s.world.amussels = 6;
        let homes: Vec<Point> = [
            (0.0, 1.0),
            (1.0, 0.0),
            (0.0, -1.0),
            (100.0, 1.0),
            (101.0, 0.0),
            (100.0, -1.0),
        ]
        .map(|(x, y)| Point::new(x, y))
        .to_vec();
        let p = partition(&s, &homes, &[0.5; 6], 7).unwrap();
        for (apad, &zone) in p.zone_of_apad.iter().enumerate() {
            assert!(
                p.clustering.centroids[zone].distance(s.fleet.apads[apad]) < 2.0,
                "{p:?}"
            );
        }
        assert_eq!(p.payloads.len(), 2);
        assert!(p.payloads[0].starts_with("aPad 1 suggesting:\n["));
    }
}
