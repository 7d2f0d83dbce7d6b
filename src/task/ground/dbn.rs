//! The dynamic Bayes net of a grounded task: which current-state, action and
//! interm fluents each next-state fluent, interm fluent and the reward read.

use super::task::{GroundTask, Op};
use petgraph::graph::{DiGraph, NodeIndex};
use std::fmt::Write;

#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Node {
    State(u32),
    Action(u32),
    Interm(u32),
    Next(u32),
    Observ(u32),
    Reward,
}

pub struct Dbn {
    pub graph: DiGraph<Node, ()>,
}

impl Dbn {
    pub fn new(task: &GroundTask) -> Dbn {
        let mut g = DiGraph::new();
        let state: Vec<NodeIndex> = (0..task.state.len())
            .map(|i| g.add_node(Node::State(i as u32)))
            .collect();
        let action: Vec<NodeIndex> = (0..task.actions.len())
            .map(|i| g.add_node(Node::Action(i as u32)))
            .collect();
        let interm: Vec<NodeIndex> = (0..task.interms.len())
            .map(|i| g.add_node(Node::Interm(i as u32)))
            .collect();
        let next: Vec<NodeIndex> = (0..task.state.len())
            .map(|i| g.add_node(Node::Next(i as u32)))
            .collect();
        let observ: Vec<NodeIndex> = (0..task.observs.len())
            .map(|i| g.add_node(Node::Observ(i as u32)))
            .collect();
        let reward = g.add_node(Node::Reward);
        let link = |g: &mut DiGraph<Node, ()>, to: NodeIndex, code: &super::Code| {
            for r in code.refs() {
                let from = match r {
                    Op::State(i) => state[i as usize],
                    Op::Action(i) => action[i as usize],
                    Op::Interm(i) => interm[i as usize],
                    Op::Next(i) => next[i as usize],
                    _ => continue,
                };
                g.add_edge(from, to, ());
            }
        };
        for (i, c) in task.interm_cpfs.iter().enumerate() {
            link(&mut g, interm[i], c);
        }
        for (i, c) in task.next_cpfs.iter().enumerate() {
            link(&mut g, next[i], c);
        }
        for (i, c) in task.observ_cpfs.iter().enumerate() {
            link(&mut g, observ[i], c);
        }
        for term in &task.reward {
            link(&mut g, reward, term);
        }
        Dbn { graph: g }
    }

    /// The parents of a node, in the order the code reads them.
    pub fn parents(&self, n: NodeIndex) -> Vec<&Node> {
        let mut v: Vec<NodeIndex> = self
            .graph
            .neighbors_directed(n, petgraph::Direction::Incoming)
            .collect();
        v.reverse();
        v.into_iter().map(|i| &self.graph[i]).collect()
    }

    /// Graphviz DOT, one column per layer: state, actions, interm, next
    /// state (with observations), reward.
    pub fn to_dot(&self, task: &GroundTask) -> String {
        let label = |n: &Node| -> String {
            match n {
                Node::State(i) => task.state[*i as usize].name.clone(),
                Node::Action(i) => task.actions[*i as usize].name.clone(),
                Node::Interm(i) => task.interms[*i as usize].name.clone(),
                Node::Next(i) => format!("{}'", task.state[*i as usize].name),
                Node::Observ(i) => task.observs[*i as usize].name.clone(),
                Node::Reward => "reward".into(),
            }
        };
        let mut s = String::new();
        let _ = writeln!(s, "digraph dbn {{");
        let _ = writeln!(s, "  rankdir=LR;");
        let _ = writeln!(
            s,
            "  label=\"{} / {}\";",
            esc(&task.domain),
            esc(&task.instance)
        );
        let _ = writeln!(s, "  node [fontname=\"Helvetica\", fontsize=10];");
        // The usual two-slice drawing: one column per layer, the state at t
        // on the left and at t+1 on the right, actions and interm fluents
        // between (newrank lets rank=same hold inside the clusters;
        // invisible edges between the columns keep them in order).
        let _ = writeln!(s, "  newrank=true; ranksep=1.2; nodesep=0.15;");
        let layers: [(&str, &str, &str, fn(&Node) -> bool); 5] = [
            ("state", "state at t", "ellipse", |n| {
                matches!(n, Node::State(_))
            }),
            ("actions", "actions at t", "box", |n| {
                matches!(n, Node::Action(_))
            }),
            ("interm", "interm at t", "ellipse", |n| {
                matches!(n, Node::Interm(_))
            }),
            ("next", "state at t+1", "ellipse", |n| {
                matches!(n, Node::Next(_) | Node::Observ(_))
            }),
            ("reward", "reward", "diamond", |n| matches!(n, Node::Reward)),
        ];
        let mut anchors = Vec::new();
        for (name, title, shape, pred) in layers {
            let members: Vec<usize> = self
                .graph
                .node_indices()
                .filter(|&i| pred(&self.graph[i]))
                .map(|i| i.index())
                .collect();
            if members.is_empty() {
                continue;
            }
            let _ = writeln!(
                s,
                "  subgraph cluster_{name} {{ label=\"{title}\"; style=rounded; color=gray70; node [shape={shape}];"
            );
            let _ = write!(s, "    {{ rank=same;");
            for &i in &members {
                let _ = write!(s, " n{i};");
            }
            let _ = writeln!(s, " }}");
            for &i in &members {
                let n = NodeIndex::new(i);
                let _ = writeln!(s, "    n{i} [label=\"{}\"];", esc(&label(&self.graph[n])));
            }
            let _ = writeln!(s, "  }}");
            anchors.push(members[0]);
        }
        for w in anchors.windows(2) {
            let _ = writeln!(s, "  n{} -> n{} [style=invis, weight=100];", w[0], w[1]);
        }
        for e in self.graph.edge_indices() {
            if let Some((a, b)) = self.graph.edge_endpoints(e) {
                let _ = writeln!(s, "  n{} -> n{};", a.index(), b.index());
            }
        }
        let _ = writeln!(s, "}}");
        s
    }
}

fn esc(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}
