# Torch-free: the weights file format.
deepaat_add_test(network_weights_file_test LABEL unit SOURCES weights_file_test.cc
  LIBS deepaat_network_api OpenSSL::Crypto)
deepaat_add_test(network_rotation_representation_test LABEL unit SOURCES rotation_representation_test.cc
  LIBS deepaat_network_api)
if(NOT DEEPAAT_WITH_TORCH)
  return()
endif()
deepaat_add_test(network_torch_model_test LABEL unit SOURCES torch_model_test.cc LIBS deepaat_network)
deepaat_add_test(network_torch_weights_test LABEL unit SOURCES torch_weights_test.cc LIBS deepaat_network)
deepaat_add_test(network_data_test LABEL unit SOURCES training_data_test.cc LIBS deepaat_network colmap_ext)
deepaat_add_test(network_shipped_weights_test LABEL e2e SOURCES shipped_weights_test.cc LIBS deepaat_network)
# The native forward pass against libtorch's.
deepaat_add_test(network_native_test LABEL e2e SOURCES native_network_test.cc LIBS deepaat_network)
add_dependencies(network_native_test deepaat)
