//! The generic path: the algorithms of [`crate::kinematics`] and [`crate::dynamics`] on
//! `f64`, looping over a chain model read at run time, behind [`Kinodynamics`].

use crate::functions::{evaluate, FunctionId};
use crate::interface::{EvalError, Kinodynamics};
use crate::model::{ChainModel, JointKind, JointLimits};
use crate::workspace::Workspace;
use std::sync::Arc;

/// A chain model with its workspace. Cloning shares the model and copies the workspace.
#[derive(Clone, Debug)]
pub struct GenericChain {
    model: Arc<ChainModel>,
    ws: Workspace<f64>,
    massless_from: Option<usize>,
}

impl GenericChain {
    pub fn new(model: impl Into<Arc<ChainModel>>) -> Self {
        let model = model.into();
        let ws = Workspace::new(&model.params);
        let massless_from = model.massless_from();
        Self {
            model,
            ws,
            massless_from,
        }
    }
    pub fn model(&self) -> &ChainModel {
        &self.model
    }
    pub fn model_arc(&self) -> Arc<ChainModel> {
        self.model.clone()
    }
}

impl Kinodynamics for GenericChain {
    fn dof(&self) -> usize {
        self.model.dof()
    }
    fn joint_name(&self, i: usize) -> &str {
        self.model.joints.get(i).map_or("", |j| j.name.as_str())
    }
    fn joint_kind(&self, i: usize) -> JointKind {
        self.model
            .joints
            .get(i)
            .map_or(JointKind::Revolute, |j| j.kind)
    }
    fn joint_limits(&self, i: usize) -> JointLimits {
        self.model
            .joints
            .get(i)
            .map_or(JointLimits::NONE, |j| j.limits)
    }
    fn backend(&self) -> crate::interface::Backend {
        crate::interface::Backend::Generic
    }
    fn massless_from(&self) -> Option<usize> {
        self.massless_from
    }
    fn eval(
        &mut self,
        f: FunctionId,
        inputs: &[&[f64]],
        outputs: &mut [&mut [f64]],
    ) -> Result<(), EvalError> {
        let spec = f.spec();
        spec.check_arguments(self.model.dof(), inputs, outputs)?;
        if let (Some(_), Some(first)) = (spec.singular, self.massless_from) {
            return Err(EvalError::Massless {
                function: spec.name,
                first_joint: first,
                dof: self.model.dof(),
            });
        }
        evaluate(f, &self.model.params, &mut self.ws, inputs, outputs);
        spec.check_outputs(outputs)
    }
}
