# Scene file + plan -> RenderScene: the one place render meets the synth pipeline.
bl_add_module(bl_rbridge DEPS bl_rworld bl_pipeline bl_bank ROOT ${PROJECT_SOURCE_DIR}/render KIND render)
