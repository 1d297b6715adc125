# coopnav_write_if_changed(PATH TEXT): writes TEXT to PATH only when it differs from what is there,
# so an unchanged generated source is not rebuilt. Shared by the Embed*.cmake scripts.
function(coopnav_write_if_changed path text)
  if(EXISTS "${path}")
    file(READ "${path}" old)
  else()
    set(old "")
  endif()
  if(NOT old STREQUAL text)
    file(WRITE "${path}" "${text}")
  endif()
endfunction()
