//! From Dirichlet evidence to class, probabilities, state and variance.

use mlmap_core::{categorical_argmax, CellState, CellValue};

/// A cell's value from its class evidence. `known` says whether the cell
/// counts as observed (in `la3dm` mode every cell of a touched block does).
pub fn dirichlet_value(evidence: &[f32], prior: f32, known: bool) -> CellValue {
    if !known {
        return CellValue::unknown();
    }
    let total: f32 = evidence.iter().map(|e| e + prior).sum();
    let class = categorical_argmax(evidence, prior);
    let probabilities: Vec<f32> = evidence.iter().map(|e| (e + prior) / total).collect();
    let p = probabilities[class];
    CellValue {
        state: if class == 0 { CellState::Free } else { CellState::Occupied },
        class: Some(class as u32),
        p: Some(p),
        variance: Some(p * (1.0 - p) / (total + 1.0)),
        probabilities: Some(probabilities),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn argmax_takes_the_first_maximum_and_class_zero_is_free() {
        let v = dirichlet_value(&[0.0, 0.0, 0.0], 1.0, true);
        assert_eq!((v.class, v.state), (Some(0), CellState::Free));
        let v = dirichlet_value(&[0.0, 3.0, 3.0], 1.0, true);
        assert_eq!((v.class, v.state), (Some(1), CellState::Occupied));
        let p = v.probabilities.unwrap();
        assert!((p[1] - 4.0 / 9.0).abs() < 1e-6);
        assert!((v.variance.unwrap() - (4.0 / 9.0) * (5.0 / 9.0) / 10.0).abs() < 1e-6);
        assert_eq!(dirichlet_value(&[1.0], 1.0, false).state, CellState::Unknown);
    }
}
