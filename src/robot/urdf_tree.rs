//! Topology checks of the URDF loader: unique names, existing links, one parent per link,
//! exactly one root, no loops.

use super::urdf::Ctx;
use crate::error::{Error, Result};
use std::collections::HashMap;

impl Ctx {
    /// Root index, each link's parent joint, each link's child joints (in file order).
    #[allow(clippy::type_complexity)]
    pub(crate) fn topology(
        &self,
        robot: &urdf_rs::Robot,
    ) -> Result<(usize, Vec<Option<usize>>, Vec<Vec<usize>>)> {
        let mut index = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if index.insert(l.name.as_str(), i).is_some() {
                return Err(self.bad(format!(
                    "link '{}' is defined twice; link names must be unique",
                    l.name
                )));
            }
        }
        let mut joint_names = HashMap::new();
        for j in &robot.joints {
            if joint_names.insert(j.name.as_str(), ()).is_some() {
                return Err(self.bad(format!(
                    "joint '{}' is defined twice; joint names must be unique",
                    j.name
                )));
            }
        }
        let n = robot.links.len();
        let mut parent_joint: Vec<Option<usize>> = vec![None; n];
        let mut children = vec![Vec::new(); n];
        for (ji, j) in robot.joints.iter().enumerate() {
            let find = |role: &str, link: &str| {
                index.get(link).copied().ok_or_else(|| {
                    self.bad(format!(
                        "joint '{}': {role} link '{link}' does not exist (no <link name=\"{link}\">)",
                        j.name
                    ))
                })
            };
            let p = find("parent", &j.parent.link)?;
            let c = find("child", &j.child.link)?;
            if p == c {
                return Err(self.bad(format!(
                    "joint '{}': link '{}' is its own parent (a cycle); a robot must be a tree",
                    j.name, j.child.link
                )));
            }
            if let Some(other) = parent_joint[c] {
                return Err(self.bad(format!(
                    "joint '{}': link '{}' is already the child of joint '{}'; a link has one \
                     parent joint (kinematic loops are not supported)",
                    j.name, j.child.link, robot.joints[other].name
                )));
            }
            parent_joint[c] = Some(ji);
            children[p].push(ji);
        }
        let roots: Vec<usize> = (0..n).filter(|&i| parent_joint[i].is_none()).collect();
        if roots.len() > 1 {
            let names: Vec<&str> = roots
                .iter()
                .map(|&i| robot.links[i].name.as_str())
                .collect();
            return Err(self.bad(format!(
                "{} root links (links that are no joint's child): '{}'; a robot must be one tree \
                 with exactly one root — connect them with joints",
                roots.len(),
                names.join("', '")
            )));
        }
        let mut reached = vec![false; n];
        if let Some(&root) = roots.first() {
            let mut stack = vec![root];
            while let Some(l) = stack.pop() {
                reached[l] = true;
                for &j in &children[l] {
                    if let Some(c) = parent_joint.iter().position(|p| *p == Some(j)) {
                        stack.push(c);
                    }
                }
            }
        }
        if let Some(start) = reached.iter().position(|r| !r) {
            return Err(self.cycle_error(robot, &parent_joint, start));
        }
        Ok((roots[0], parent_joint, children))
    }

    /// Follows parent joints from a link that cannot reach the root until a link repeats.
    fn cycle_error(
        &self,
        robot: &urdf_rs::Robot,
        parent_joint: &[Option<usize>],
        start: usize,
    ) -> Error {
        let mut seen = vec![false; parent_joint.len()];
        let mut l = start;
        while !seen[l] {
            seen[l] = true;
            let Some(j) = parent_joint[l] else { break };
            let Some(p) = robot
                .links
                .iter()
                .position(|x| x.name == robot.joints[j].parent.link)
            else {
                break;
            };
            l = p;
        }
        let joint = parent_joint[l].map_or("?", |j| robot.joints[j].name.as_str());
        self.bad(format!(
            "joint '{joint}' closes a loop through link '{}'; a robot must be a tree with one \
             root (kinematic loops are not supported)",
            robot.links[l].name
        ))
    }
}
