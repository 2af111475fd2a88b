//! Regular 2-D grids of values loaded from CSV, sampled bilinearly.
//!
//! File format: a header row naming the columns, then one row per grid node, in any
//! order. Two columns give the node position, `x_m` and `y_m` (world ENU, m); the
//! others are the values the caller asks for by name (e.g. `u_m_s,v_m_s` for a
//! current field, `depth_m` for bathymetry). Nodes must form a complete regular
//! grid: every combination of the distinct x and y values present exactly once,
//! equally spaced along each axis.

use std::path::{Path, PathBuf};

use thiserror::Error;

/// Why a grid file could not be used.
#[derive(Debug, Error)]
pub enum GridError {
    #[error("{path}: cannot read")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}:{line}: {message}")]
    Format {
        path: PathBuf,
        line: u64,
        message: String,
    },
    #[error("{path}: {message}")]
    Shape { path: PathBuf, message: String },
}

/// A regular grid with `channels` values per node.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid2 {
    /// Position of node (0, 0) (m).
    pub origin_m: [f32; 2],
    /// Node spacing along x and y (m).
    pub spacing_m: [f32; 2],
    /// Node counts along x and y.
    pub size: [usize; 2],
    channels: usize,
    /// Values, row-major in y then x: `values[(iy * nx + ix) * channels + c]`.
    values: Vec<f32>,
}

impl Grid2 {
    /// Reads the grid at `path`, keeping the columns named in `value_columns` in that order.
    pub fn from_csv(path: &Path, value_columns: &[&str]) -> Result<Self, GridError> {
        let text = std::fs::read_to_string(path).map_err(|source| GridError::Io {
            path: path.into(),
            source,
        })?;
        Self::from_csv_str(&text, path, value_columns)
    }

    /// Parses grid CSV text; `path` is used only in error messages.
    pub fn from_csv_str(
        text: &str,
        path: &Path,
        value_columns: &[&str],
    ) -> Result<Self, GridError> {
        let format = |line: u64, message: String| GridError::Format {
            path: path.into(),
            line,
            message,
        };
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(text.as_bytes());
        let headers = reader
            .headers()
            .map_err(|e| format(1, e.to_string()))?
            .clone();
        let column = |name: &str| {
            headers.iter().position(|h| h == name).ok_or_else(|| {
                format(
                    1,
                    format!(
                        "missing column `{name}` (columns are {:?})",
                        headers.iter().collect::<Vec<_>>()
                    ),
                )
            })
        };
        let ix = column("x_m")?;
        let iy = column("y_m")?;
        let ivals = value_columns
            .iter()
            .map(|c| column(c))
            .collect::<Result<Vec<_>, _>>()?;
        let mut rows = Vec::new();
        for record in reader.records() {
            let record =
                record.map_err(|e| format(e.position().map_or(0, |p| p.line()), e.to_string()))?;
            let line = record.position().map_or(0, |p| p.line());
            let field = |i: usize| -> Result<f32, GridError> {
                let raw = record.get(i).unwrap_or("");
                let v: f32 = raw.parse().map_err(|_| {
                    format(
                        line,
                        format!("column `{}`: expected a number, got `{raw}`", &headers[i]),
                    )
                })?;
                if !v.is_finite() {
                    return Err(format(
                        line,
                        format!(
                            "column `{}`: expected a finite number, got `{raw}`",
                            &headers[i]
                        ),
                    ));
                }
                Ok(v)
            };
            let vals = ivals
                .iter()
                .map(|&i| field(i))
                .collect::<Result<Vec<_>, _>>()?;
            rows.push((field(ix)?, field(iy)?, vals, line));
        }
        Self::from_nodes(rows, path, value_columns.len())
    }

    fn from_nodes(
        rows: Vec<(f32, f32, Vec<f32>, u64)>,
        path: &Path,
        channels: usize,
    ) -> Result<Self, GridError> {
        let shape = |message: String| GridError::Shape {
            path: path.into(),
            message,
        };
        let axis = |coords: Vec<f32>, name: &str| -> Result<(f32, f32, usize), GridError> {
            let mut c = coords;
            c.sort_by(f32::total_cmp);
            c.dedup();
            if c.len() < 2 {
                return Err(shape(format!(
                    "expected at least 2 distinct {name} values, got {}",
                    c.len()
                )));
            }
            let step = (c[c.len() - 1] - c[0]) / (c.len() - 1) as f32;
            for (i, v) in c.iter().enumerate() {
                if (c[0] + step * i as f32 - v).abs() > 1e-3 * step.max(1e-3) {
                    return Err(shape(format!(
                        "{name} values are not equally spaced (value {v})"
                    )));
                }
            }
            Ok((c[0], step, c.len()))
        };
        let (x0, dx, nx) = axis(rows.iter().map(|r| r.0).collect(), "x_m")?;
        let (y0, dy, ny) = axis(rows.iter().map(|r| r.1).collect(), "y_m")?;
        if rows.len() != nx * ny {
            return Err(shape(format!(
                "expected {nx}×{ny} = {} nodes, got {} rows",
                nx * ny,
                rows.len()
            )));
        }
        let mut values = vec![f32::NAN; nx * ny * channels];
        for (x, y, vals, line) in rows {
            let i = ((x - x0) / dx).round() as usize;
            let j = ((y - y0) / dy).round() as usize;
            let slot = &mut values[(j * nx + i) * channels..(j * nx + i + 1) * channels];
            if !slot[0].is_nan() {
                return Err(GridError::Format {
                    path: path.into(),
                    line,
                    message: format!("node ({x}, {y}) given twice"),
                });
            }
            slot.copy_from_slice(&vals);
        }
        Ok(Self {
            origin_m: [x0, y0],
            spacing_m: [dx, dy],
            size: [nx, ny],
            channels,
            values,
        })
    }

    /// Values at node `(ix, iy)`.
    pub fn node(&self, ix: usize, iy: usize) -> &[f32] {
        let start = (iy * self.size[0] + ix) * self.channels;
        &self.values[start..start + self.channels]
    }

    /// Bilinear interpolation of channel `c` at `(x, y)`; positions outside the grid take the
    /// value at the nearest edge.
    pub fn sample(&self, c: usize, x: f32, y: f32) -> f32 {
        let fx = ((x - self.origin_m[0]) / self.spacing_m[0]).clamp(0.0, (self.size[0] - 1) as f32);
        let fy = ((y - self.origin_m[1]) / self.spacing_m[1]).clamp(0.0, (self.size[1] - 1) as f32);
        let (i, j) = (
            (fx as usize).min(self.size[0] - 2),
            (fy as usize).min(self.size[1] - 2),
        );
        let (tx, ty) = (fx - i as f32, fy - j as f32);
        let v = |a: usize, b: usize| self.node(a, b)[c];
        let bottom = v(i, j) * (1.0 - tx) + v(i + 1, j) * tx;
        let top = v(i, j + 1) * (1.0 - tx) + v(i + 1, j + 1) * tx;
        bottom * (1.0 - ty) + top * ty
    }

    /// Mean of channel `c` over all nodes.
    pub fn mean(&self, c: usize) -> f32 {
        let n = self.size[0] * self.size[1];
        (0..n)
            .map(|i| self.values[i * self.channels + c])
            .sum::<f32>()
            / n as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_interpolates() {
        let text = "x_m,y_m,u_m_s,v_m_s\n0,0,0,1\n10,0,1,1\n0,10,0,2\n10,10,1,2\n";
        let g = Grid2::from_csv_str(text, Path::new("t.csv"), &["u_m_s", "v_m_s"]).unwrap();
        assert_eq!(g.size, [2, 2]);
        assert!((g.sample(0, 5.0, 5.0) - 0.5).abs() < 1e-6);
        assert!((g.sample(1, 5.0, 2.5) - 1.25).abs() < 1e-6);
        assert!((g.sample(0, 50.0, 5.0) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn reports_line_of_a_bad_value_and_missing_nodes() {
        let bad = "x_m,y_m,depth_m\n0,0,1\n1,0,oops\n";
        let err = Grid2::from_csv_str(bad, Path::new("b.csv"), &["depth_m"])
            .unwrap_err()
            .to_string();
        assert!(err.contains("b.csv:3") && err.contains("oops"), "{err}");
        let holes = "x_m,y_m,depth_m\n0,0,1\n1,0,1\n0,1,1\n";
        let err = Grid2::from_csv_str(holes, Path::new("h.csv"), &["depth_m"])
            .unwrap_err()
            .to_string();
        assert!(err.contains("2×2"), "{err}");
        let missing = Grid2::from_csv_str(bad, Path::new("m.csv"), &["u_m_s"])
            .unwrap_err()
            .to_string();
        assert!(missing.contains("u_m_s"), "{missing}");
    }
}
