bl_add_module(bl_synthesis DEPS bl_io bl_rootmotion)
# The exact pass's per-frame sqrt loop vectorises only when sqrt need not set
# errno (its arguments are sums of squares; the results are the same).
target_compile_options(bl_synthesis PRIVATE -fno-math-errno)
