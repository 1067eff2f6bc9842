# One library per engine layer. Dependencies point one way:
#   core <- mesh <- gpu <- (diffusion, implicit, abstraction, coabstraction, scene, render)
# No Vulkan type appears outside the gpu (and later render) layer.
add_subdirectory(core)
add_subdirectory(mesh)
add_subdirectory(gpu)
add_subdirectory(diffusion)
add_subdirectory(implicit)
add_subdirectory(abstraction)
add_subdirectory(coabstraction)
add_subdirectory(render)
