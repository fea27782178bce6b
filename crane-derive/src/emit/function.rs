//! One straight-line function body from a set of graph roots.
//!
//! The reachable nodes are emitted in id order (a topological order): a node used more than
//! once gets one `let`, a node used once is written inline into its user. `sin` and `cos` of
//! the same argument become one `sin_cos`. Elementary functions are called through
//! `::crane_runtime::math`, so the code builds without `std`.
//!
//! [`Guard::Checked`] bodies return a `Result`: the input arrays are checked finite first,
//! each LDL' pivot of M is checked finite and positive right after it is computed, and the
//! outputs are checked before they are written, cheaply: one `is_finite` on a balanced sum of
//! all of them, and only if that fails (a non-finite output, or an overflow of the sum of
//! finite ones) the outputs are checked one quantity at a time.
//!
//! With [`Scalar::Generic`] the same nodes are rendered over a scalar type parameter `T:
//! crane_runtime::dual::Real` instead of `f64` (constants `T::from(c)`, functions through
//! `Real`/`RuleScalar`, no `sin_cos` fusion, never checked), for the independent dual-number
//! path.
//!
//! Expressions are built as tokens; the parentheses a precedence needs are explicit
//! parenthesized groups, so the tokens read back as the same expression tree.

use super::lit;
use crate::ir::{Graph, Node, NodeId, Var};
use crate::parse::ast::Func;
use proc_macro2::{Ident, TokenStream};
use quote::{format_ident, quote};
use std::collections::HashMap;

/// How an output is written.
pub enum Write {
    /// `sink(index.., value);`, a call of a sink closure.
    Call {
        /// The closure (`out`, `out_a`).
        sink: Ident,
        /// Its leading index arguments.
        index: Vec<usize>,
    },
    /// `place = value;` (e.g. `out[1][2]`).
    Assign(TokenStream),
}

impl Write {
    /// `sink(index.., value);` for the named sink.
    pub fn call(sink: &str, index: &[usize]) -> Write {
        Write::Call {
            sink: format_ident!("{}", sink),
            index: index.to_vec(),
        }
    }

    /// The statement writing `value`.
    fn statement(&self, value: &TokenStream) -> TokenStream {
        match self {
            Write::Call { sink, index } => {
                let index = index.iter().map(|&i| lit::index(i));
                quote!(#sink(#(#index,)* #value);)
            }
            Write::Assign(place) => quote!(#place = #value;),
        }
    }
}

/// One output of a body.
pub struct Output {
    /// How it is written.
    pub write: Write,
    /// The graph node.
    pub root: NodeId,
    /// The quantity it belongs to, as `DynamicsError::NonFiniteOutput` names it (`"A"`).
    pub what: &'static str,
}

/// What a body checks.
pub enum Guard {
    /// Nothing: the body is a plain expression list.
    Unchecked,
    /// Inputs, pivots and outputs; the body ends with `Ok(..)`.
    Checked {
        /// Expressions (array elements) that must be finite, checked first.
        finite: Vec<TokenStream>,
        /// Pivot nodes (`(index, node)`) checked finite and positive when computed.
        pivots: Vec<(usize, NodeId)>,
    },
}

/// The scalar type a body computes in.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Scalar {
    /// `f64`, with elementary functions through `::crane_runtime::math`.
    F64,
    /// The generic scalar `T: Real` (leaves must already be `T`).
    Generic,
}

/// What to emit.
pub struct Body<'a> {
    /// The source expression of each leaf (e.g. `p.M`, `x[2]`).
    pub leaf: &'a dyn Fn(Var) -> TokenStream,
    /// The local name a leaf gets (e.g. `phi`).
    pub leaf_name: &'a dyn Fn(Var) -> Ident,
    /// The outputs, written in order after every check passed.
    pub outputs: Vec<Output>,
    /// What is checked.
    pub guard: Guard,
    /// The final expression (e.g. `Ok(())`), if any.
    pub tail: Option<TokenStream>,
    /// The scalar type the body computes in.
    pub scalar: Scalar,
}

/// Operator precedence of a rendered expression: higher binds tighter.
const SUM: u8 = 1;
const PRODUCT: u8 = 2;
const PREFIX: u8 = 3;
const ATOM: u8 = 4;

struct Emitter<'a> {
    graph: &'a Graph,
    /// Local names of let-bound nodes.
    names: HashMap<NodeId, Ident>,
    /// The scalar type rendered in.
    scalar: Scalar,
}

/// The path of the `f64` elementary functions as the generated code names it.
fn math() -> TokenStream {
    quote!(::crane_runtime::math)
}

/// The error type as the generated code names it.
fn error_type() -> TokenStream {
    quote!(::crane_runtime::DynamicsError)
}

/// A constant: bare (`-2.0`), and as an operand (`(-2.0)`: a negative literal is
/// parenthesized wherever it stands).
fn literal(c: f64) -> (TokenStream, TokenStream) {
    let bare = lit::number(c);
    let operand = if c < 0.0 && c.is_finite() {
        quote!((#bare))
    } else {
        bare.clone()
    };
    (bare, operand)
}

impl Emitter<'_> {
    /// The expression of `id` as a function argument: no outer parentheses (a negative
    /// literal is rendered `-2.0` there, as rustc would flag `(-2.0)` as an argument).
    fn argument(&self, id: NodeId) -> TokenStream {
        match self.graph.node(id) {
            Node::Const(bits) if self.scalar == Scalar::F64 && !self.names.contains_key(&id) => {
                literal(f64::from_bits(bits)).0
            }
            _ => self.expr(id).0,
        }
    }

    fn wrap(&self, id: NodeId, min: u8) -> TokenStream {
        let (s, p) = self.expr(id);
        if p < min {
            quote!((#s))
        } else {
            s
        }
    }

    /// The expression of `id` and its precedence.
    fn expr(&self, id: NodeId) -> (TokenStream, u8) {
        if let Some(n) = self.names.get(&id) {
            return (quote!(#n), ATOM);
        }
        let generic = self.scalar == Scalar::Generic;
        let math = math();
        match self.graph.node(id) {
            Node::Const(bits) if generic => {
                // `T::from((-2.0))` would be flagged by rustc's `unused_parens`.
                let c = literal(f64::from_bits(bits)).0;
                (quote!(T::from(#c)), ATOM)
            }
            Node::Const(bits) => (literal(f64::from_bits(bits)).1, ATOM),
            Node::Var(_) => unreachable!("leaves are always named"),
            Node::Add(a, b) => {
                let (a, b) = (self.wrap(a, SUM), self.wrap(b, SUM));
                (quote!(#a + #b), SUM)
            }
            Node::Sub(a, b) => {
                let (a, b) = (self.wrap(a, SUM), self.wrap(b, PRODUCT));
                (quote!(#a - #b), SUM)
            }
            Node::Mul(a, b) => {
                let (a, b) = (self.wrap(a, PRODUCT), self.wrap(b, PRODUCT));
                (quote!(#a * #b), PRODUCT)
            }
            Node::Div(a, b) => {
                let (a, b) = (self.wrap(a, PRODUCT), self.wrap(b, PREFIX));
                (quote!(#a / #b), PRODUCT)
            }
            Node::Neg(a) => {
                let a = self.wrap(a, ATOM);
                (quote!(-#a), PREFIX)
            }
            Node::Powi(a, n) if generic => {
                let (a, n) = (self.wrap(a, ATOM), lit::exponent(n));
                (quote!(#a.powi(#n)), ATOM)
            }
            Node::Powi(a, n) => {
                let (a, n) = (self.argument(a), lit::exponent(n));
                (quote!(#math::powi(#a, #n)), ATOM)
            }
            Node::Func(f, a) if generic => {
                let x = self.wrap(a, ATOM);
                match f {
                    Func::Sin | Func::Cos | Func::Sqrt => {
                        let name = format_ident!("{}", f.name());
                        (quote!(#x.#name()), ATOM)
                    }
                    _ => {
                        let variant = format_ident!("{}", format!("{f:?}"));
                        (
                            quote!(#x.apply(::crane_runtime::dual::rules::Func::#variant)),
                            ATOM,
                        )
                    }
                }
            }
            Node::Func(f, a) => {
                let (name, a) = (format_ident!("{}", f.name()), self.argument(a));
                (quote!(#math::#name(#a)), ATOM)
            }
            // `RuleScalar::signum` is already 0 at 0.
            Node::Signum(a) if generic => {
                let x = self.wrap(a, ATOM);
                (quote!(#x.signum()), ATOM)
            }
            // 0 at 0, NaN at NaN (without `f64::signum`, which `core` may lack).
            Node::Signum(a) => {
                let x = self.wrap(a, ATOM);
                (
                    quote!((if #x > 0.0 { 1.0 } else if #x < 0.0 { -1.0 } else { #x })),
                    ATOM,
                )
            }
        }
    }
}

/// Renders `body` as statements (without the surrounding `fn`).
pub fn render(graph: &Graph, body: &Body) -> TokenStream {
    let err = error_type();
    let no_pivots = Vec::new();
    let (finite, pivots, checked) = match &body.guard {
        Guard::Unchecked => (&[][..], &no_pivots, false),
        Guard::Checked { finite, pivots } => (&finite[..], pivots, true),
    };
    let fused = body.scalar == Scalar::F64;
    let mut roots: Vec<NodeId> = body.outputs.iter().map(|o| o.root).collect();
    roots.extend(pivots.iter().map(|p| p.1));
    let needed = graph.reachable(&roots);
    let mut uses = vec![0usize; needed.len()];
    for (id, &n) in needed.iter().enumerate() {
        if n {
            for c in graph.node(id as NodeId).children() {
                uses[c as usize] += 1;
            }
        }
    }
    for o in &body.outputs {
        uses[o.root as usize] += 1;
    }
    // sin and cos of one argument: computed together.
    let mut sin_of: HashMap<NodeId, NodeId> = HashMap::new();
    let mut cos_of: HashMap<NodeId, NodeId> = HashMap::new();
    for (id, &n) in needed.iter().enumerate() {
        match graph.node(id as NodeId) {
            // The generic scalar has no fused `sin_cos`.
            Node::Func(Func::Sin, a) if n && fused => {
                sin_of.insert(a, id as NodeId);
            }
            Node::Func(Func::Cos, a) if n && fused => {
                cos_of.insert(a, id as NodeId);
            }
            _ => {}
        }
    }
    let mut paired: HashMap<NodeId, (NodeId, NodeId)> = HashMap::new();
    for (a, &s) in &sin_of {
        if let Some(&c) = cos_of.get(a) {
            paired.insert(s.min(c), (s, c));
            paired.insert(s.max(c), (s, c));
        }
    }
    let signum_args: std::collections::HashSet<NodeId> = (0..needed.len() as NodeId)
        .filter(|&id| needed[id as usize])
        .filter_map(|id| match graph.node(id) {
            Node::Signum(a) => Some(a),
            _ => None,
        })
        .collect();
    let pivot_index: HashMap<NodeId, usize> = pivots.iter().map(|&(i, n)| (n, i)).collect();
    let must_bind = |id: NodeId| {
        let node = graph.node(id);
        match node {
            Node::Const(_) => false,
            Node::Var(_) => true,
            _ => {
                uses[id as usize] > 1
                    || paired.contains_key(&id)
                    || pivot_index.contains_key(&id)
                    || signum_args.contains(&id)
            }
        }
    };

    let mut out = TokenStream::new();
    if !finite.is_empty() {
        out.extend(quote! {
            if !(#(#finite.is_finite())&*) {
                return Err(#err::NonFiniteInput);
            }
        });
    }
    let mut em = Emitter {
        graph,
        names: HashMap::new(),
        scalar: body.scalar,
    };
    let math = math();
    for id in 0..needed.len() as NodeId {
        if !needed[id as usize] || !must_bind(id) || em.names.contains_key(&id) {
            continue;
        }
        if let Node::Var(v) = graph.node(id) {
            let (name, value) = ((body.leaf_name)(v), (body.leaf)(v));
            out.extend(quote!(let #name = #value;));
            em.names.insert(id, name);
        } else if let Some(&(s, c)) = paired.get(&id) {
            let Node::Func(_, a) = graph.node(s) else {
                unreachable!("paired nodes are sin/cos")
            };
            let arg = em.argument(a);
            let (ts, tc) = (format_ident!("t{}", s), format_ident!("t{}", c));
            out.extend(quote!(let (#ts, #tc) = #math::sin_cos(#arg);));
            em.names.insert(s, ts);
            em.names.insert(c, tc);
        } else {
            let (e, _) = em.expr(id);
            let t = format_ident!("t{}", id);
            out.extend(quote!(let #t = #e;));
            em.names.insert(id, t);
        }
        if let Some(&j) = pivot_index.get(&id) {
            let name = &em.names[&id];
            let j = lit::index(j);
            out.extend(quote! {
                if !(#name > 0.0 && #name.is_finite()) {
                    return Err(#err::SingularInertia { index: #j, pivot: #name });
                }
            });
        }
    }
    // The outputs, as names (checked) or expressions (unchecked).
    let mut values = Vec::with_capacity(body.outputs.len());
    for (k, o) in body.outputs.iter().enumerate() {
        let constant = matches!(graph.node(o.root), Node::Const(_));
        if checked && !constant && !em.names.contains_key(&o.root) {
            let (e, _) = em.expr(o.root);
            let name = format_ident!("o{}", k);
            out.extend(quote!(let #name = #e;));
            values.push(quote!(#name));
        } else {
            values.push(em.expr(o.root).0);
        }
    }
    // Constants and the checked inputs are finite already; a node output twice is tested once.
    let mut tested = std::collections::HashSet::new();
    let mut groups: Vec<(&'static str, Vec<&TokenStream>)> = Vec::new();
    for (o, v) in body.outputs.iter().zip(&values) {
        let known_finite = match graph.node(o.root) {
            Node::Const(_) => true,
            Node::Var(v) => !matches!(v, Var::Param(_)),
            _ => false,
        };
        if !checked || known_finite || !tested.insert(o.root) {
            continue;
        }
        match groups.iter_mut().find(|g| g.0 == o.what) {
            Some(g) => g.1.push(v),
            None => groups.push((o.what, vec![v])),
        }
    }
    if !groups.is_empty() {
        let all: Vec<&TokenStream> = groups.iter().flat_map(|g| g.1.iter().copied()).collect();
        let sum = balanced_sum(&all);
        let tests = groups.iter().map(|(what, vs)| {
            quote! {
                if !(#(#vs.is_finite())&*) {
                    return Err(#err::NonFiniteOutput { what: #what });
                }
            }
        });
        out.extend(quote! {
            if !(#sum).is_finite() {
                #(#tests)*
            }
        });
    }
    for (o, v) in body.outputs.iter().zip(&values) {
        out.extend(o.write.statement(v));
    }
    if let Some(t) = &body.tail {
        out.extend(t.clone());
    }
    out
}

/// `a + b + ...` as a balanced tree: depth `log2 n` instead of a chain of `n - 1` additions.
fn balanced_sum(terms: &[&TokenStream]) -> TokenStream {
    match terms {
        [] => quote!(0.0),
        [one] => (*one).clone(),
        _ => {
            let (l, r) = terms.split_at(terms.len() / 2);
            let wrap = |t: &[&TokenStream]| {
                let s = balanced_sum(t);
                if t.len() > 1 {
                    quote!((#s))
                } else {
                    s
                }
            };
            let (l, r) = (wrap(l), wrap(r));
            quote!(#l + #r)
        }
    }
}
