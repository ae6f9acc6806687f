# One thin main per executable: parse, call the library, report (ARCHITECTURE.md §2).
diastereo_add_tool(rpc-info LIBS diastereo_rpc)
diastereo_add_tool(synth-scene LIBS diastereo_synth)
set(DIASTEREO_TOOLS rpc-info synth-scene PARENT_SCOPE)
