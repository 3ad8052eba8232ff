# The daemon's layers: net/ is the TLS peer mesh (privauctiond_net, namespace privauctiond::net).
add_subdirectory(net)
