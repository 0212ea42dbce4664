add_executable(vtk-embed main.cpp)
target_link_libraries(vtk-embed PRIVATE voxflow::vtk VTK::IOXML VTK::IOImage VTK::FiltersModeling
  VTK::RenderingOpenGL2 VTK::RenderingAnnotation VTK::RenderingFreeType VTK::InteractionStyle
  voxflow_warnings)
# VTK's object factories (the OpenGL implementations of renderers, mappers, actors).
vtk_module_autoinit(TARGETS vtk-embed MODULES VTK::RenderingOpenGL2 VTK::RenderingFreeType
  VTK::InteractionStyle)
