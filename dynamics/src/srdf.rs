//! Named poses of an SRDF file (`<group_state>`, as MoveIt and Pinocchio read them).
//!
//! ```
//! let srdf = r#"<robot name="r"><group_state name="half_sitting" group="all">
//!   <joint name="root_joint" value="0 0 1 0 0 0 1"/><joint name="knee" value="0.8"/>
//! </group_state></robot>"#;
//! let pose = pfc_dynamics::srdf::group_state(srdf, "half_sitting").unwrap();
//! assert_eq!(pose["knee"], 0.8);
//! assert!(!pose.contains_key("root_joint"));
//! ```

use std::collections::BTreeMap;

use xml::reader::{EventReader, XmlEvent};

/// Why a pose was not read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SrdfError {
    /// Not XML.
    #[error("SRDF: {0}")]
    Parse(String),
    /// No such pose.
    #[error("the SRDF has no group_state '{name}' (it has: {known})")]
    NoPose {
        /// The pose asked.
        name: String,
        /// The poses it has.
        known: String,
    },
    /// A joint value that is no number.
    #[error("the SRDF's pose '{pose}' gives joint '{joint}' the value '{value}', no number")]
    BadValue {
        /// The pose.
        pose: String,
        /// The joint.
        joint: String,
        /// Its value.
        value: String,
    },
}

/// The joint values of the `<group_state name="{name}">` of `text`: one number per joint
/// (joints with several values, such as a free-flyer's, are left out).
pub fn group_state(text: &str, name: &str) -> Result<BTreeMap<String, f64>, SrdfError> {
    let mut known = Vec::new();
    let mut inside = false;
    let mut found = false;
    let mut out = BTreeMap::new();
    for event in EventReader::new(text.as_bytes()) {
        match event.map_err(|e| SrdfError::Parse(e.to_string()))? {
            XmlEvent::StartElement {
                name: tag,
                attributes,
                ..
            } => {
                let attr = |key: &str| {
                    attributes
                        .iter()
                        .find(|a| a.name.local_name == key)
                        .map(|a| a.value.clone())
                };
                if tag.local_name == "group_state" {
                    let state = attr("name").unwrap_or_default();
                    inside = state == name;
                    found |= inside;
                    known.push(state);
                } else if inside && tag.local_name == "joint" {
                    let (Some(joint), Some(value)) = (attr("name"), attr("value")) else {
                        continue;
                    };
                    if value.split_whitespace().count() != 1 {
                        continue;
                    }
                    let x = value
                        .trim()
                        .parse::<f64>()
                        .map_err(|_| SrdfError::BadValue {
                            pose: name.to_string(),
                            joint: joint.clone(),
                            value: value.clone(),
                        })?;
                    out.insert(joint, x);
                }
            }
            XmlEvent::EndElement { name: tag } if tag.local_name == "group_state" => {
                inside = false;
            }
            _ => {}
        }
    }
    if !found {
        return Err(SrdfError::NoPose {
            name: name.to_string(),
            known: known.join(", "),
        });
    }
    Ok(out)
}
