# One thin main per executable: parse, call the library, report (ARCHITECTURE.md §2).
diastereo_add_tool(rpc-info LIBS diastereo_rpc)
diastereo_add_tool(synth-scene LIBS diastereo_synth)
diastereo_add_tool(lightglue-match LIBS diastereo_match)
diastereo_add_tool(pair-classify LIBS diastereo_match)
diastereo_add_tool(rpc-rectify LIBS diastereo_rectify)
diastereo_add_tool(sgm-match LIBS diastereo_stereo)
set(DIASTEREO_TOOLS rpc-info synth-scene lightglue-match pair-classify rpc-rectify sgm-match PARENT_SCOPE)
