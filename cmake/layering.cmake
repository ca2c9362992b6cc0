# The layering the code follows (README, "Layout"): apps -> sim -> io -> perception, control ->
# common. perception, io and control never see the simulator: neither they nor anything they link, however
# indirectly, may be MuJoCo, OpenGL (EGL, OSMesa, GLX) or traytwin_sim. Checked when CMake
# configures, so that a link line that breaks it fails the build rather than a later test.
set(TRAYTWIN_SIMULATOR_LIBS "mujoco|EGL|OSMesa|OpenGL|GLX|glfw|traytwin_sim|(^|[/:])(lib)?GL(\\.so.*)?$")

function(traytwin_forbid_simulator target)
  set(seen "")
  set(queue ${target})
  while(queue)
    list(POP_FRONT queue item)
    # static libraries pass their private links on as $<LINK_ONLY:x>
    string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" item "${item}")
    if(item STREQUAL "" OR item IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${item})
    if(item MATCHES "${TRAYTWIN_SIMULATOR_LIBS}")
      message(FATAL_ERROR "${target} links ${item}, which belongs to the simulator: perception and "
                          "control must build and run without MuJoCo or OpenGL (cmake/layering.cmake)")
    endif()
    if(TARGET ${item})
      get_target_property(links ${item} LINK_LIBRARIES)
      get_target_property(interface ${item} INTERFACE_LINK_LIBRARIES)
      foreach(link IN LISTS links interface)
        if(link AND NOT link MATCHES "-NOTFOUND$")
          list(APPEND queue ${link})
        endif()
      endforeach()
    endif()
  endwhile()
endfunction()
