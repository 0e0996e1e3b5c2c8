//! Force models by name: the one mapping from a document's or command line's
//! [`ForceModelName`] to the [`ForceModel`] the measures use.

use std::path::Path;

use crate::doc::grasp::{ForceModelName, GraspDoc};
use crate::{Error, Result};

use super::ForceModel;

impl ForceModel {
    /// The force model `name`; `groups` gives the partition of the contact indices and is
    /// called only for [`ForceModelName::Groups`].
    pub fn named(name: ForceModelName, groups: impl FnOnce() -> Vec<Vec<usize>>) -> ForceModel {
        match name {
            ForceModelName::Sum => ForceModel::Sum,
            ForceModelName::Max => ForceModel::Max,
            ForceModelName::Groups => ForceModel::Groups(groups()),
        }
    }

    /// The force model of a grasp document: `chosen` (a command line's `--force-model`)
    /// when given, else the document's, else `sum`; `groups` takes the document's `groups`,
    /// and their absence is an error naming `file`.
    pub fn of_grasp(
        doc: &GraspDoc,
        file: &Path,
        chosen: Option<ForceModelName>,
    ) -> Result<ForceModel> {
        let name = chosen.or(doc.force_model).unwrap_or(ForceModelName::Sum);
        if name == ForceModelName::Groups && doc.groups.is_none() {
            return Err(Error::input(
                file,
                "groups",
                "force model groups needs `groups` in the document",
            )
            .with_hint("add \"groups\": [[0, 1], [2, 3]] (a partition of the contact indices)"));
        }
        Ok(ForceModel::named(name, || {
            doc.groups.clone().unwrap_or_default()
        }))
    }
}
