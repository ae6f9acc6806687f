# One thin main per executable: parse, call the library, report (ARCHITECTURE.md §2).
set(DIASTEREO_TOOLS rpc-info)
diastereo_add_tool(rpc-info LIBS diastereo_rpc)
set(DIASTEREO_TOOLS ${DIASTEREO_TOOLS} PARENT_SCOPE)
