use crate::ModelError;
use nalgebra::Matrix3;

/// The largest task: the full twist.
pub const MAX_TASK_ROWS: usize = 6;

/// Linear (translation) or angular (rotation) twist component.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    Linear,
    Angular,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
}

/// The frame whose axes a component is expressed in. Both use the tip origin as reference
/// point; they differ only in the axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    Base,
    Tool,
}

/// One task row: e.g. "angular y in the tool frame".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Component {
    pub motion: Motion,
    pub axis: Axis,
    pub frame: Frame,
}

impl Component {
    pub const fn new(motion: Motion, axis: Axis, frame: Frame) -> Self {
        Self {
            motion,
            axis,
            frame,
        }
    }

    /// Parses `"lin x base"`, `"ang z tool"` (also `linear`/`angular`).
    pub fn parse(text: &str) -> Result<Self, ModelError> {
        let words: Vec<&str> = text.split_whitespace().collect();
        let bad = || {
            ModelError::Task(format!(
                "component '{text}' is not of the form '<lin|ang> <x|y|z> <base|tool>'"
            ))
        };
        let [motion, axis, frame] = words.as_slice() else {
            return Err(bad());
        };
        let motion = match *motion {
            "lin" | "linear" => Motion::Linear,
            "ang" | "angular" => Motion::Angular,
            _ => return Err(bad()),
        };
        let axis = match *axis {
            "x" => Axis::X,
            "y" => Axis::Y,
            "z" => Axis::Z,
            _ => return Err(bad()),
        };
        let frame = match *frame {
            "base" => Frame::Base,
            "tool" => Frame::Tool,
            _ => return Err(bad()),
        };
        Ok(Self {
            motion,
            axis,
            frame,
        })
    }

    fn axis_index(self) -> usize {
        match self.axis {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The row offset of this component's block (linear or angular) in the 6×n Jacobian.
    fn block(self) -> usize {
        match self.motion {
            Motion::Linear => 0,
            Motion::Angular => 3,
        }
    }
}

impl std::fmt::Display for Component {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let motion = match self.motion {
            Motion::Linear => "lin",
            Motion::Angular => "ang",
        };
        let axis = ["x", "y", "z"][self.axis_index()];
        let frame = match self.frame {
            Frame::Base => "base",
            Frame::Tool => "tool",
        };
        write!(f, "{motion} {axis} {frame}")
    }
}

/// Which twist components a solver controls: the rows of the m×n task Jacobian.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Task {
    components: Vec<Component>,
    /// Whether `components` is [`FULL_BASE`] (the task Jacobian is then the geometric one).
    full_base: bool,
}

/// The full twist `[vx vy vz wx wy wz]` in base axes, in the geometric Jacobian's row order.
const FULL_BASE: [Component; 6] = {
    use {Axis::*, Frame::Base, Motion::*};
    [
        Component::new(Linear, X, Base),
        Component::new(Linear, Y, Base),
        Component::new(Linear, Z, Base),
        Component::new(Angular, X, Base),
        Component::new(Angular, Y, Base),
        Component::new(Angular, Z, Base),
    ]
};

impl Task {
    /// A task of 1 to 6 distinct components.
    pub fn new(components: Vec<Component>) -> Result<Self, ModelError> {
        if components.is_empty() || components.len() > MAX_TASK_ROWS {
            return Err(ModelError::Task(format!(
                "a task has 1 to {MAX_TASK_ROWS} components, not {}",
                components.len()
            )));
        }
        for (i, c) in components.iter().enumerate() {
            if components[..i].contains(c) {
                return Err(ModelError::Task(format!("component '{c}' is listed twice")));
            }
        }
        let full_base = components == FULL_BASE;
        Ok(Self {
            components,
            full_base,
        })
    }

    /// The full twist `[vx vy vz wx wy wz]` in base axes.
    pub fn full_base() -> Self {
        Self {
            components: FULL_BASE.to_vec(),
            full_base: true,
        }
    }

    pub fn components(&self) -> &[Component] {
        &self.components
    }

    /// m, the number of task rows.
    pub fn rows(&self) -> usize {
        self.components.len()
    }

    /// Fills the m×n task Jacobian from the 6×n base-axes geometric Jacobian and the tip
    /// rotation (base ← tip): each column is [`Task::project_twist`] of a geometric column.
    /// Each row is the dot product of a geometric column with a fixed 6-vector (a unit vector
    /// for a base row, a tool axis in its block for a tool row), formed once per call, so that
    /// the columns are plain arithmetic with no per-entry dispatch; the full base twist is a
    /// copy. Both matrices' columns are contiguous (an owned matrix's are).
    pub fn task_jacobian(
        &self,
        geometric: faer::MatRef<'_, f64>,
        tip_rotation: &Matrix3<f64>,
        mut out: faer::MatMut<'_, f64>,
    ) {
        assert_eq!(geometric.nrows(), 6);
        assert_eq!(out.nrows(), self.rows());
        assert_eq!(out.ncols(), geometric.ncols());
        let mut selectors = [[0.0; 6]; MAX_TASK_ROWS];
        for (selector, c) in selectors.iter_mut().zip(&self.components) {
            let block = c.block();
            match c.frame {
                Frame::Base => selector[block + c.axis_index()] = 1.0,
                Frame::Tool => {
                    let axis = tip_rotation.column(c.axis_index());
                    selector[block..block + 3].copy_from_slice(&[axis[0], axis[1], axis[2]]);
                }
            }
        }
        for j in 0..geometric.ncols() {
            // As a slice: faer's element iterator costs several times the copy at this size.
            let twist: [f64; 6] = geometric
                .col(j)
                .try_as_col_major()
                .expect("a geometric Jacobian has contiguous columns")
                .as_slice()
                .try_into()
                .expect("six rows, asserted above");
            let column = out.as_mut().col_mut(j).try_as_col_major_mut();
            let column = column
                .expect("an owned matrix has contiguous columns")
                .as_slice_mut();
            if self.full_base {
                column.copy_from_slice(&twist);
                continue;
            }
            for (entry, selector) in column.iter_mut().zip(&selectors) {
                *entry = selector.iter().zip(&twist).map(|(s, t)| s * t).sum();
            }
        }
    }

    /// The task's components of a base-axes twist `[vx vy vz wx wy wz]` at a tip rotation
    /// (base ← tip), into `out[..m]`: the rows the task Jacobian maps joint motion to, so that
    /// a pose error projected this way is the δx a step removes.
    pub fn project_twist(&self, twist: &[f64; 6], tip_rotation: &Matrix3<f64>, out: &mut [f64]) {
        for (value, c) in out.iter_mut().zip(&self.components) {
            *value = c.of_twist(twist, tip_rotation);
        }
    }
}

impl Component {
    /// This component of a base-axes twist: a base row reads it, a tool row is the tool axis
    /// dotted with the linear or angular block.
    #[inline]
    fn of_twist(self, twist: &[f64; 6], tip_rotation: &Matrix3<f64>) -> f64 {
        let block = &twist[self.block()..self.block() + 3];
        match self.frame {
            Frame::Base => block[self.axis_index()],
            Frame::Tool => {
                let axis = tip_rotation.column(self.axis_index());
                axis[0] * block[0] + axis[1] * block[1] + axis[2] * block[2]
            }
        }
    }
}
