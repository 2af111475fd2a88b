//! Consensus between aPads (thesis §3.2, option 3): every aPad plans with its own seed and
//! broadcasts its solution and cost in its status-message payload; once the first report
//! arrives a timeout starts, and all aPads adopt the lowest-cost solution reported by then.
//!
//! Payload text, as logged in the 2018 trials (Fig. 3.18):
//!
//! ```text
//! aPad 1 suggesting:
//! [0,0,0,4,1,3,0,2,5]
//! Cost: -8.057555
//! ```
//! (the cost is written at full `f64` round-trip precision here.)

use crate::PlannerError;

/// One aPad's reported solution.
#[derive(Clone, Debug, PartialEq)]
pub struct Proposal {
    /// Proposing aPad id, ≥ 1.
    pub apad: u32,
    /// 0-delimited route vector (eq. 3.1).
    pub solution: Vec<u32>,
    /// Its cost (eq. 3.2).
    pub cost: f64,
    /// When the report was received, s since planning started.
    pub reported_at_s: f64,
}

/// Encodes the payload of `p` as in the original status messages.
pub fn encode_payload(p: &Proposal) -> String {
    let genes: Vec<String> = p.solution.iter().map(u32::to_string).collect();
    format!(
        "aPad {} suggesting:\n[{}]\nCost: {}",
        p.apad,
        genes.join(","),
        p.cost
    )
}

/// Reads a payload written by [`encode_payload`], received at `reported_at_s`.
pub fn decode_payload(payload: &str, reported_at_s: f64) -> Result<Proposal, PlannerError> {
    let bad = |reason: &str| PlannerError::Payload {
        payload: payload.to_string(),
        reason: reason.to_string(),
    };
    let mut lines = payload.lines();
    let apad = lines
        .next()
        .and_then(|l| l.strip_prefix("aPad "))
        .and_then(|l| l.strip_suffix(" suggesting:"))
        .and_then(|id| id.parse().ok())
        .ok_or_else(|| bad("expected a first line `aPad <id> suggesting:`"))?;
    let genes = lines
        .next()
        .and_then(|l| l.strip_prefix('['))
        .and_then(|l| l.strip_suffix(']'))
        .ok_or_else(|| bad("expected a second line `[g1,g2,...]`"))?;
    let solution = if genes.trim().is_empty() {
        Vec::new()
    } else {
        genes
            .split(',')
            .map(|g| g.trim().parse())
            .collect::<Result<Vec<u32>, _>>()
            .map_err(|_| bad("expected non-negative integer genes"))?
    };
    let cost = lines
        .next()
        .and_then(|l| l.strip_prefix("Cost: "))
        .and_then(|c| c.parse().ok())
        .ok_or_else(|| bad("expected a third line `Cost: <number>`"))?;
    Ok(Proposal {
        apad,
        solution,
        cost,
        reported_at_s,
    })
}

/// Option 3: the lowest-cost proposal among those received within `timeout_s` of the first
/// report (ties go to the lower aPad id); `None` without proposals.
pub fn agree(proposals: &[Proposal], timeout_s: f64) -> Option<&Proposal> {
    let first = proposals
        .iter()
        .map(|p| p.reported_at_s)
        .min_by(f64::total_cmp)?;
    proposals
        .iter()
        .filter(|p| p.reported_at_s <= first + timeout_s)
        .min_by(|a, b| a.cost.total_cmp(&b.cost).then(a.apad.cmp(&b.apad)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn proposal(apad: u32, cost: f64, at: f64) -> Proposal {
        Proposal {
            apad,
            solution: vec![0, 0, 0, 4, 1, 3, 0, 2, 5],
            cost,
            reported_at_s: at,
        }
    }

    #[test]
    fn payload_round_trips_in_the_original_format() {
        let p = proposal(1, -8.057555, 0.0);
        let text = encode_payload(&p);
        assert_eq!(
            text,
            "aPad 1 suggesting:\n[0,0,0,4,1,3,0,2,5]\nCost: -8.057555"
        );
        assert_eq!(decode_payload(&text, 0.0).unwrap(), p);
        assert!(decode_payload("aPad x suggesting:\n[1]\nCost: 1", 0.0).is_err());
        assert!(decode_payload("aPad 1 suggesting:\n[1,-2]\nCost: 1", 0.0).is_err());
    }

    #[test]
    fn late_reports_after_the_timeout_are_ignored() {
        // The Fig. 3.18 costs: aPad 1 is best; it reports at 0 s here, the others later.
        let ps = [
            proposal(2, -8.043867, 29.3),
            proposal(1, -8.057555, 0.0),
            proposal(3, -7.503373, 42.8),
        ];
        assert_eq!(agree(&ps, 60.0).unwrap().apad, 1);
        let late_best = [proposal(2, -8.0, 0.0), proposal(1, -9.0, 61.0)];
        assert_eq!(agree(&late_best, 60.0).unwrap().apad, 2);
        assert_eq!(agree(&late_best, 61.0).unwrap().apad, 1);
        assert!(agree(&[], 1.0).is_none());
    }
}
