//! crane-derive: model file -> parse -> symbolic IR -> derive -> check -> emit.
#![allow(dead_code)]
mod check;
mod derive;
mod emit;
mod ir;
mod parse;
