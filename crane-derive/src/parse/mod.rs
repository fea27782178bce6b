//! Front end: model file (RON) -> resolved [`ast::Model`].
pub mod ast;
