mod sync;
mod tagged;
