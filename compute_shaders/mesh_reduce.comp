#version 450
// Placeholder: replaced by the real reduction kernel.
layout(local_size_x = 64) in;
void main() {}
